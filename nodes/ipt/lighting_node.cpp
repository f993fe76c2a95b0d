// ipt.lighting — emitter detection and the lighting solve (docs/method.md §6)
// -----------------------------------------------------------------------------------------
// Detection: per triangle the mean of the pixels whose centre ray hits it; an emitter when the
// maximum channel exceeds `ldr_threshold` (0.99, saturated) for LDR input, or `hdr_threshold`
// (radiance) for HDR input; an object's detections are dropped when they hold less than
// `min_object_fraction` of the pixels that see the object (highlights, lit patches); with
// `grow_unobserved`, triangles no view sees that touch a detected emitter of the same object
// join (ipt/emitter_detection.h). Solve: one RGB emission per emitter triangle, Le = max(theta, 0),
// double-sided, with the materials frozen at the field's base means (identity per-object
// transforms). Each training pixel is rendered with one bounce (NEE on the emitters + BRDF
// sampling, power-heuristic MIS; a BRDF ray hitting a non-emitter returns the SLF value and
// stops), `spp` samples. The result is linear in Le, so the renderer records a sparse transport
// matrix once and the emission is found by
//   method = "linear"     weighted non-negative least squares in radiance space, re-weighted
//                         at the prediction (weights (exposure CRF')^2: first-order LDR MSE),
//                         clamped pixels as an active set (they bind below the clamp)
//   method = "iterative"  Adam on MSE(clamp(CRF(L), 0, 0.9), clamp(LDR, 0, 0.9))
// (`compare` runs both and publishes both losses and times). Emitters also reflect: a sample
// that reaches an emitter carries its Le plus the light its surface (the frozen field's k_d)
// reflects from the SLF and from the other emitters, estimated with `reflection_samples` cosine
// rays per triangle and side (ipt/emitter_reflection.h; v8 — before, the solve put the
// reflection into Le: the demo's lamp came out 25 % too bright with exact materials).
// `object_smoothing` (linear method, default 0) pulls each triangle toward its object's mean
// emission: one light, one colour, without fixing the mean (docs/inverse-rendering.md, "The
// lighting solve against the truth", has what it moves). Emitters that no pixel constrains
// are pruned ("no signal"), then the seen ones whose brightest channel is below `prune_fraction`
// of the strongest seen one's (v10: never-observed pieces neither are pruned so nor set the
// scale; ipt/lighting_solve.h prune_dim_emitters); the rest are re-solved. The default is "linear": see docs/inverse-rendering.md.
// Never-observed surfaces (v9, `unobserved_emitters`, linear method): every object's triangles
// that no view hits at a pixel centre are candidates too, one unknown per connected piece
// (ipt/emitter_columns.h) under a sparsity prior (`unobserved_sparsity`; a piece emits only when
// it explains light the seen emitters leave unexplained), relaxed (re-solved without the prior);
// kept pieces are real emitters and reported in EmitterSet::unobserved and the metrics
// unobserved_*. Bounded (v9): `solve_seconds` caps the linear solves (all rounds together), and
// when detection flags more than `max_emitter_unknowns` triangles or more than
// `max_emitter_pixel_fraction` of the observed pixels (a saturated input) each object's
// detected triangles share one unknown; a mostly saturated input is a warning.
// Residual report (v9): per object the relative residual of the training pixels under the
// solved lighting (metrics residual.<object>), a warning naming those above
// `unexplained_threshold`.
//
// Parameters: method, spp (128), reflection_samples (256), object_smoothing (0), ldr_threshold, hdr_threshold,
//   min_object_fraction (0.5), grow_unobserved, prune_fraction (0.05),
//   iterations / learning_rate (iterative), max_pixels (65536) / pixel_stride (training pixels),
//   gamma (LDR response guess without camera_response), compare, unobserved_emitters (true) /
//   unobserved_sparsity (0.01) / unobserved_pieces (4), max_emitter_unknowns (2048) /
//   max_emitter_pixel_fraction (0.5), solve_seconds (120), unexplained_threshold (0.3).
// Metrics: emitters_detected, emitters_rejected_inconsistent, emitters_grown, emitters_kept, pruned_no_signal, pruned_dim, loss, rays,
//   seconds_transport, seconds_solve (and linear_/iterative_ loss/seconds with compare), saturated_fraction,
//   emitters_grouped_by_object, unobserved_candidates / _kept / _rejected / _power (+ unobserved_power.<object>),
//   nnls_sweeps, solve_converged, residual, residual.<object>, residual_worst, objects_unexplained.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iterator>
#include <map>

#include "iif/registry.h"
#include "ipt/emitter_columns.h"
#include "ipt/emitter_detection.h"
#include "ipt/lighting_solve.h"
#include "ipt/node_common.h"
#include "ipt/shading_points.h"

namespace iif::ipt {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// How well the solved lighting explains the images, per object (relative_residual_by_object):
// metrics residual.<object> and residual (all pixels), and a warning naming the objects above
// `threshold` (their light, or their material, is not what the solve assumed).
void report_residuals(NodeContext& ctx, const Mesh& mesh, const TransportMatrix& T, const std::vector<ShadingPoint>& pts,
                      const std::vector<Vec3f>& le, const LightingOptions& lo, double threshold) {
  std::vector<int32_t> object_of(pts.size(), -1), all(pts.size(), 0);
  for (size_t p = 0; p < pts.size(); ++p)
    if (pts[p].prim >= 0 && size_t(pts[p].prim) < mesh.object_id.size()) object_of[p] = mesh.object_id[size_t(pts[p].prim)];
  const auto rel = relative_residual_by_object(T, pts, le, lo, object_of, mesh.object_names.size());
  ctx.metric("residual", relative_residual_by_object(T, pts, le, lo, all, 1)[0]);
  std::string unexplained;
  size_t count = 0;
  double worst = 0;
  for (size_t o = 0; o < rel.size(); ++o) {
    if (rel[o] < 0) continue;
    ctx.metric("residual." + mesh.object_names[o], rel[o]);
    worst = std::max(worst, rel[o]);
    if (rel[o] > threshold) {
      char part[160];
      std::snprintf(part, sizeof part, "%s%s (%.2f)", count ? ", " : "", mesh.object_names[o].c_str(), rel[o]);
      unexplained += part;
      ++count;
    }
  }
  ctx.metric("residual_worst", worst);
  ctx.metric("objects_unexplained", double(count));
  ctx.metric("unexplained_threshold", threshold);
  if (count)
    ctx.warn("the solved lighting leaves the light of " + std::to_string(count) + " object(s) unexplained (relative residual above " +
             std::to_string(threshold).substr(0, 4) + "): " + unexplained);
}

// The never-observed pieces share this fraction of the NEE light samples when seen emitters are
// candidates too (SolveColumns::light_weights; only the noise depends on it).
constexpr float kUnobservedLightShare = 0.25f;
// More than this fraction of the pixels saturated: the input is said to be saturated.
constexpr double kMostOfTheScene = 0.5;

NodeDef make_lighting_node() {
  NodeSchema s("ipt.lighting", 10, "detects emitting triangles and solves their RGB emission with materials frozen");
  s.input("scene", "Scene")
      .input("gbuffers", "GBuffers", "pixel-centre hits (render.gbuffer, spp 1)")
      .input("slf", "SurfaceLightField", "indirect light")
      .input("materials", "MaterialField", "frozen base materials (fused field)")
      .optional_input("camera_response", "CameraResponse", "LDR response; default x^(1/gamma)")
      .output("emitters", "EmitterSet")
      .param_enum("method", "linear", {"linear", "iterative"}, "how the emission is solved")
      .param_int("spp", 128, 1, 65536, "one-bounce samples per training pixel")
      .param_int("reflection_samples", 256, 0, 1 << 20,
                 "cosine rays per emitter triangle and side estimating the light emitters reflect (ipt/emitter_reflection.h); 0 = emitters carry Le only")
      .param_float("ldr_threshold", 0.99, 0, 1, "LDR: a triangle emits when its mean pixel max channel exceeds this")
      .param_float("hdr_threshold", 1.0, 0, 1e9, "HDR: a triangle emits when its mean radiance max channel exceeds this")
      .param_float("min_object_fraction", 0.5, 0, 1,
                   "keep an object's saturated triangles only when this fraction of its observed pixels is saturated (highlights and lit patches are not)")
      .param_bool("grow_unobserved", true,
                  "add unobserved triangles of a detected emitter's object that touch it (e.g. a lamp's top cap)")
      .param_bool("unobserved_emitters", true,
                  "linear method: every object's never-observed surfaces are candidate emitters, one unknown per connected piece, under a sparsity prior (ipt/emitter_columns.h); false = the published detected emitters only, docs/method.md §6.5")
      .param_float("unobserved_sparsity", 0.01, 0, 1,
                   "a never-observed piece emits only when it alone would explain more than this fraction of the weighted squared residual the indirect light leaves (LightingOptions::sparsity)")
      .param_int("unobserved_pieces", 4, 1, 1024, "never-observed pieces per object at most (the largest; the rest join the last)")
      .param_int("max_emitter_unknowns", 2048, 1, 1 << 24,
                 "more detected triangles than this: one emission unknown per object instead of per triangle")
      .param_float("max_emitter_pixel_fraction", 0.5, 0, 1,
                   "detected triangles on more than this fraction of the observed pixels (a saturated input): one unknown per object; 1 = never")
      .param_float("solve_seconds", 120, 0, 1e6,
                   "wall-clock budget of the node's linear solves together (their NNLS sweeps); reaching it is a warning; 0 = none")
      .param_float("unexplained_threshold", 0.3, 0, 1e6,
                   "warn about the objects whose relative re-render residual under the solved lighting exceeds this (metrics residual.<object>)")
      .param_float("object_smoothing", 0.0, 0, 1e6,
                   "linear method: pull each emitter toward its object's mean emission (x the normal matrix's mean diagonal; 0 = independent triangles)")
      .param_float("prune_fraction", 0.05, 0, 1, "prune emitters below this fraction of the strongest")
      .param_int("iterations", 300, 1, 100000, "iterative method: Adam steps")
      .param_float("learning_rate", 0.05, 1e-6, 10, "iterative method: Adam step, relative to the initial emission")
      .param_int("max_pixels", 65536, 0, 1LL << 40, "training pixels at most (a regular grid); 0 = all")
      .param_int("pixel_stride", 1, 1, 1024, "training-pixel grid stride (at least)")
      .param_float("gamma", 2.2, 0.5, 5.0, "camera-response guess for LDR input without camera_response")
      .param_bool("compare", false, "run both methods and publish their losses and times");
  add_pass_param(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    if (skip_camera_response_pass(ctx, *scene)) {
      ctx.output("emitters", std::make_shared<EmitterSet>());
      return;
    }
    auto g = ctx.require<GBuffers>("gbuffers");
    auto slf = ctx.require<SurfaceLightField>("slf");
    auto field = ctx.require<MaterialField>("materials");
    check_gbuffers(*scene, *g, ctx);
    auto crf_in = ctx.input_as<CameraResponse>("camera_response");
    const Mesh& mesh = scene->mesh;
    LightingOptions lo;
    lo.ldr = scene->ldr;
    lo.crf = response_for(*scene, crf_in.get(), ctx.param<double>("gamma"));
    lo.iterations = int(ctx.param<int64_t>("iterations"));
    lo.learning_rate = ctx.param<double>("learning_rate");
    lo.group_smoothing = ctx.param<double>("object_smoothing");
    lo.max_seconds = ctx.param<double>("solve_seconds");
    const std::string method = ctx.param<std::string>("method");
    if (lo.group_smoothing > 0 && method != "linear")
      ctx.warn("object_smoothing applies to method \"linear\" only: the iterative solve ignores it");
    bool use_unobserved = ctx.param<bool>("unobserved_emitters");
    if (use_unobserved && method != "linear") {
      ctx.warn("unobserved_emitters needs method \"linear\" (its sparsity prior): the iterative solve uses the detected emitters only");
      use_unobserved = false;
    }
    const double sparsity = ctx.param<double>("unobserved_sparsity");

    DetectionOptions dopt;
    dopt.ldr_threshold = float(ctx.param<double>("ldr_threshold"));
    dopt.hdr_threshold = float(ctx.param<double>("hdr_threshold"));
    dopt.min_object_fraction = float(ctx.param<double>("min_object_fraction"));
    auto obs = observe_triangles(*scene, *g, lo.crf);
    const double saturated = obs.pixels ? double(obs.saturated) / double(obs.pixels) : 0.0;
    ctx.metric("saturated_fraction", saturated);
    if (saturated > kMostOfTheScene) {
      char msg[256];
      std::snprintf(msg, sizeof msg,
                    "input saturated: %.0f %% of the pixels have a channel >= %.2f, so the exposure is lost and emission "
                    "cannot be told from lit surfaces; the solved lighting (and what is fitted under it) is unreliable",
                    100.0 * saturated, double(kSaturatedPixel));
      ctx.warn(msg);
    }
    auto det = detect_emitters(*scene, obs, dopt);
    ctx.metric("emitters_detected", double(det.triangles.size()));
    ctx.metric("emitters_rejected_inconsistent", double(det.rejected_inconsistent));
    uint64_t detected_pixels = 0;
    for (uint32_t t : det.triangles) detected_pixels += obs.count[t];
    const bool by_object =
        det.triangles.size() > size_t(ctx.param<int64_t>("max_emitter_unknowns")) ||
        (obs.pixels && double(detected_pixels) > ctx.param<double>("max_emitter_pixel_fraction") * double(obs.pixels));
    ctx.metric("emitters_grouped_by_object", by_object ? 1 : 0);
    if (by_object)
      ctx.warn("detection flags " + std::to_string(det.triangles.size()) + " triangles on " +
               std::to_string(int(100.0 * double(detected_pixels) / double(std::max<uint64_t>(obs.pixels, 1)))) +
               " % of the observed pixels: one emission unknown per object instead of per triangle");
    std::vector<UnobservedGroup> groups;
    if (use_unobserved) groups = unobserved_groups(mesh, obs.count, int(ctx.param<int64_t>("unobserved_pieces")));
    ctx.metric("unobserved_candidates", double(groups.size()));
    auto out = std::make_shared<EmitterSet>();
    if (det.triangles.empty() && groups.empty()) {
      ctx.warn(std::string("no emitter detected (no triangle's mean ") + (scene->ldr ? "pixel" : "radiance") +
               " exceeds the threshold): emitters too dim or not in view; the scene is lit by the SLF only");
      ctx.skip("no emitter detected: nothing to solve");
      ctx.metric("emitters_kept", 0);
      ctx.output("emitters", out);
      return;
    }
    if (det.triangles.empty())
      ctx.info("no emitter detected: solving for emission on the never-observed surfaces only");

    auto sel = select_training_pixels(*g, int(ctx.param<int64_t>("pixel_stride")),
                                      size_t(ctx.param<int64_t>("max_pixels")));
    auto pts = make_shading_points(*scene, *g, sel, field.get());
    RayScene rays(mesh);
    const int spp = int(ctx.param<int64_t>("spp"));
    const int reflection_samples = int(ctx.param<int64_t>("reflection_samples"));
    const float prune_fraction = float(ctx.param<double>("prune_fraction"));
    double seconds_transport = 0, seconds_solve = 0, seconds_linear = 0, rays_traced = 0;
    size_t no_signal = 0, dim = 0, unobserved_rejected = 0;
    SolveStats all_stats;

    // One round: transport of the candidate set (per triangle, then merged into its columns),
    // solve, prune ("no signal", never-observed pieces the prior kept at 0, then dim), re-solve
    // without the prior (the pieces it let through get their unshrunk emission).
    struct Round {
      SolveColumns cols;
      std::vector<UnobservedGroup> groups;
      std::vector<Vec3f> le;  // per column
      std::vector<uint8_t> active;
      TransportMatrix T;
    };
    auto run_round = [&](SolveColumns cols, std::vector<UnobservedGroup> round_groups, bool compare) {
      Round r;
      r.cols = std::move(cols);
      r.groups = std::move(round_groups);
      auto t0 = Clock::now();
      EmitterGeometry em(mesh, r.cols.triangles, r.cols.light_weights(mesh, kUnobservedLightShare));
      ctx.progress(0.05, "transport of " + std::to_string(pts.size()) + " pixels, " +
                             std::to_string(r.cols.triangles.size()) + " emitter candidates in " +
                             std::to_string(r.cols.columns()) + " unknowns");
      EmitterReflection reflection = emitter_reflection(rays, em, *slf, *field, reflection_samples, ctx.seed() ^ 0x5bd1e995u);
      r.T = merge_columns(build_transport(rays, em, *slf, pts, spp, ctx.seed(), &reflection), r.cols.column_of,
                          r.cols.smoothing_groups());
      seconds_transport += since(t0);
      rays_traced += double(pts.size()) * spp * 2;  // NEE shadow ray + BRDF ray per sample
      rays_traced += double(r.cols.triangles.size()) * 2 * reflection_samples;  // the reflection estimate
      ctx.check_cancelled();
      const size_t C = r.cols.columns();
      LightingOptions penalised = lo;
      penalised.sparsity = sparsity;
      penalised.penalised.assign(C, 0);
      for (size_t c = 0; c < C; ++c) penalised.penalised[c] = r.cols.column_group[c] >= 0;
      auto sig = emitter_signal(r.T);
      r.active.assign(C, 0);
      for (size_t e = 0; e < C; ++e) {
        r.active[e] = sig[e] > 0;
        no_signal += !r.active[e] && r.cols.column_group[e] < 0;
        unobserved_rejected += !r.active[e] && r.cols.column_group[e] >= 0;
      }
      // Linear: with the prior and relaxed (never-observed pieces at 0 switched off in act).
      auto solve = [&](const std::string& m, const LightingOptions& o, std::vector<uint8_t>& act,
                       const std::vector<Vec3f>& start) {
        if (m != "linear") return solve_iterative(r.T, pts, o, act, start);
        SolveStats st;
        size_t off = 0;
        LightingOptions capped = o;  // solve_seconds is the budget of all of the node's linear solves
        if (lo.max_seconds > 0) capped.max_seconds = std::max(lo.max_seconds - seconds_linear, 1e-6);
        auto t = Clock::now();
        auto le = solve_linear_relaxed(r.T, pts, capped, act, &off, &st);
        seconds_linear += since(t);
        unobserved_rejected += off;
        all_stats.converged = all_stats.converged && st.converged;
        all_stats.timed_out = all_stats.timed_out || st.timed_out;
        all_stats.nnls_calls += st.nnls_calls;
        all_stats.sweeps += st.sweeps;
        return le;
      };
      if (compare) {
        for (std::string m : {"linear", "iterative"}) {
          auto t = Clock::now();
          auto act = r.active;
          const size_t before = unobserved_rejected;
          auto le = solve(m, penalised, act, r.cols.init);
          unobserved_rejected = before;
          ctx.metric(m + "_seconds", since(t));
          ctx.metric(m + "_loss", lighting_loss(r.T, pts, le, lo));
        }
      }
      auto t1 = Clock::now();
      r.le = solve(method, penalised, r.active, r.cols.init);
      const size_t pruned = prune_dim_emitters(r.le, r.cols.column_group, prune_fraction, r.active);
      dim += pruned;
      if (pruned) r.le = solve(method, lo, r.active, r.le);  // re-solve without the pruned ones (and the prior)
      seconds_solve += since(t1);
      return r;
    };

    auto singles_init = det.initial_radiance;
    Round r = run_round(make_columns(mesh, det.triangles, singles_init, by_object, groups, {}), groups,
                        ctx.param<bool>("compare"));
    std::vector<uint32_t> pruned;
    size_t grown_kept = 0;
    if (ctx.param<bool>("grow_unobserved")) {
      // Grow from the seen survivors of the first round (emitter_detection.h says why not from all).
      std::vector<uint32_t> kept;
      std::vector<Vec3f> kept_le;
      std::vector<UnobservedGroup> kept_groups;
      std::vector<Vec3f> kept_group_le;
      for (size_t c = 0; c < r.cols.columns(); ++c)
        if (r.active[c] && r.cols.column_group[c] >= 0) {
          kept_groups.push_back(r.groups[size_t(r.cols.column_group[c])]);
          kept_group_le.push_back(r.le[c]);
        }
      for (size_t i = 0; i < r.cols.triangles.size(); ++i) {
        const uint32_t c = r.cols.column_of[i];
        if (r.cols.column_group[c] >= 0) continue;
        if (r.active[c]) {
          kept.push_back(r.cols.triangles[i]);
          kept_le.push_back(r.le[c]);
        } else {
          pruned.push_back(r.cols.triangles[i]);
        }
      }
      auto grown = grow_unobserved(*scene, obs, kept);
      ctx.metric("emitters_grown", double(grown.size()));
      if (!grown.empty()) {
        // Second round over kept + grown (their own unknowns, starting from the kept triangles'
        // mean of their object) and the never-observed pieces that survived, less the grown ones.
        std::map<int32_t, std::pair<Vec3f, int>> object_mean;
        for (size_t i = 0; i < kept.size(); ++i) {
          auto& m = object_mean[mesh.object_id[kept[i]]];
          m.first += kept_le[i];
          m.second++;
        }
        std::vector<uint32_t> singles = kept;
        std::vector<Vec3f> init = kept_le;
        for (uint32_t t : grown) {
          const auto& m = object_mean[mesh.object_id[t]];
          singles.push_back(t);
          init.push_back(m.second ? m.first / float(m.second) : Vec3f(0));
        }
        std::vector<UnobservedGroup> next_groups;
        std::vector<Vec3f> next_le;
        for (size_t k = 0; k < kept_groups.size(); ++k) {
          UnobservedGroup gr = kept_groups[k];
          std::vector<uint32_t> rest;
          std::set_difference(gr.triangles.begin(), gr.triangles.end(), grown.begin(), grown.end(), std::back_inserter(rest));
          if (rest.empty()) continue;
          gr.area = 0;
          for (uint32_t t : rest) gr.area += triangle_area(mesh, t);
          gr.triangles = std::move(rest);
          next_groups.push_back(std::move(gr));
          next_le.push_back(kept_group_le[k]);
        }
        r = run_round(make_columns(mesh, singles, init, by_object, next_groups, next_le), next_groups, false);
        for (size_t i = 0; i < r.cols.triangles.size(); ++i)
          grown_kept += r.active[r.cols.column_of[i]] && std::binary_search(grown.begin(), grown.end(), r.cols.triangles[i]);
      }
    }
    // The emitters: every triangle of an active column with that column's emission; the
    // never-observed pieces also reported on their own.
    double unobserved_power = 0;
    std::map<int32_t, double> power_by_object;
    for (size_t i = 0; i < r.cols.triangles.size(); ++i) {
      const uint32_t c = r.cols.column_of[i];
      if (r.active[c]) {
        out->emitters.triangles.push_back(r.cols.triangles[i]);
        out->emitters.radiance.push_back(r.le[c]);
      } else if (r.cols.column_group[c] < 0) {
        pruned.push_back(r.cols.triangles[i]);
      }
    }
    for (size_t c = 0; c < r.cols.columns(); ++c) {
      if (!r.active[c] || r.cols.column_group[c] < 0) continue;
      const UnobservedGroup& gr = r.groups[size_t(r.cols.column_group[c])];
      UnobservedEmitter u{gr.object, uint32_t(gr.triangles.size()), gr.area, r.le[c]};
      out->unobserved.push_back(u);
      const Vec3f p = u.power();
      const double mean_power = (double(p.x) + p.y + p.z) / 3.0;
      unobserved_power += mean_power;
      power_by_object[gr.object] += mean_power;
      char msg[256];
      std::snprintf(msg, sizeof msg, "unobserved emitter on %s: %u never-seen triangles, %.4g m^2, radiance (%.3g, %.3g, %.3g), power %.4g (2 pi radiance area)",
                    gr.object >= 0 && size_t(gr.object) < mesh.object_names.size() ? mesh.object_names[size_t(gr.object)].c_str() : "(no object)",
                    u.triangles, double(u.area), double(u.radiance.x), double(u.radiance.y), double(u.radiance.z), mean_power);
      ctx.info(msg);
    }
    for (const auto& [obj, pw] : power_by_object)
      if (obj >= 0 && size_t(obj) < mesh.object_names.size()) ctx.metric("unobserved_power." + mesh.object_names[size_t(obj)], pw);
    std::sort(pruned.begin(), pruned.end());
    pruned.erase(std::unique(pruned.begin(), pruned.end()), pruned.end());  // round 1's, listed again when nothing grew
    out->pruned = std::move(pruned);
    ctx.metric("seconds_transport", seconds_transport);
    ctx.metric("seconds_solve", seconds_solve);
    ctx.metric("pixels", double(pts.size()));
    ctx.metric("rays", rays_traced);
    ctx.metric("emitters_kept", double(out->emitters.triangles.size()));
    ctx.metric("emitters_grown_kept", double(grown_kept));
    ctx.metric("pruned_no_signal", double(no_signal));
    ctx.metric("pruned_dim", double(dim));
    ctx.metric("unobserved_kept", double(out->unobserved.size()));
    ctx.metric("unobserved_rejected", double(unobserved_rejected));
    ctx.metric("unobserved_power", unobserved_power);
    ctx.metric("nnls_sweeps", double(all_stats.sweeps));
    ctx.metric("solve_converged", all_stats.converged ? 1 : 0);
    ctx.metric("loss", lighting_loss(r.T, pts, r.le, lo));
    if (no_signal) ctx.info(std::to_string(no_signal) + " emitter candidates receive no signal from any training pixel: pruned");
    if (all_stats.timed_out)
      ctx.warn("the linear solve reached its time cap (solve_seconds): the emission is the last iterate, not converged");
    else if (!all_stats.converged)
      ctx.warn("the linear solve reached its sweep cap before converging: the emission is the last iterate");
    report_residuals(ctx, mesh, r.T, pts, r.le, lo, ctx.param<double>("unexplained_threshold"));
    ctx.output("emitters", out);
  };
  return def;
}

}  // namespace
IIF_REGISTER_TYPE(EmitterSet);
IIF_REGISTER_TYPE(CameraResponse);
IIF_REGISTER_NODE(make_lighting_node);
}  // namespace iif::ipt
