// ipt.lighting — emitter detection and the lighting solve (METHOD §5)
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
// are pruned ("no signal"), then those whose brightest channel is below `prune_fraction` of the
// strongest; the rest are re-solved. The default is "linear": see docs/inverse-rendering.md.
//
// Parameters: method, spp (128), reflection_samples (256), object_smoothing (0), ldr_threshold, hdr_threshold,
//   min_object_fraction (0.5), grow_unobserved, prune_fraction (0.05),
//   iterations / learning_rate (iterative), max_pixels (65536) / pixel_stride (training pixels),
//   gamma (LDR response guess without camera_response), compare.
// Metrics: emitters_detected, emitters_rejected_inconsistent, emitters_grown, emitters_kept, pruned_no_signal, pruned_dim, loss, rays,
//   seconds_transport, seconds_solve (and linear_/iterative_ loss/seconds with compare).
#include <algorithm>
#include <chrono>
#include <map>

#include "iif/registry.h"
#include "ipt/emitter_detection.h"
#include "ipt/lighting_solve.h"
#include "ipt/node_common.h"
#include "ipt/shading_points.h"

namespace iif::ipt {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

NodeDef make_lighting_node() {
  NodeSchema s("ipt.lighting", 8, "detects emitting triangles and solves their RGB emission with materials frozen");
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
    LightingOptions lo;
    lo.ldr = scene->ldr;
    lo.crf = response_for(*scene, crf_in.get(), ctx.param<double>("gamma"));
    lo.iterations = int(ctx.param<int64_t>("iterations"));
    lo.learning_rate = ctx.param<double>("learning_rate");
    lo.group_smoothing = ctx.param<double>("object_smoothing");
    if (lo.group_smoothing > 0 && ctx.param<std::string>("method") != "linear")
      ctx.warn("object_smoothing applies to method \"linear\" only: the iterative solve ignores it");

    DetectionOptions dopt;
    dopt.ldr_threshold = float(ctx.param<double>("ldr_threshold"));
    dopt.hdr_threshold = float(ctx.param<double>("hdr_threshold"));
    dopt.min_object_fraction = float(ctx.param<double>("min_object_fraction"));
    auto obs = observe_triangles(*scene, *g, lo.crf);
    auto det = detect_emitters(*scene, obs, dopt);
    ctx.metric("emitters_detected", double(det.triangles.size()));
    ctx.metric("emitters_rejected_inconsistent", double(det.rejected_inconsistent));
    auto out = std::make_shared<EmitterSet>();
    if (det.triangles.empty()) {
      ctx.warn(std::string("no emitter detected (no triangle's mean ") + (scene->ldr ? "pixel" : "radiance") +
               " exceeds the threshold): emitters too dim or not in view; the scene is lit by the SLF only");
      ctx.skip("no emitter detected: nothing to solve");
      ctx.metric("emitters_kept", 0);
      ctx.output("emitters", out);
      return;
    }

    auto sel = select_training_pixels(*g, int(ctx.param<int64_t>("pixel_stride")),
                                      size_t(ctx.param<int64_t>("max_pixels")));
    auto pts = make_shading_points(*scene, *g, sel, field.get());
    RayScene rays(scene->mesh);
    const int spp = int(ctx.param<int64_t>("spp"));
    const int reflection_samples = int(ctx.param<int64_t>("reflection_samples"));
    const std::string method = ctx.param<std::string>("method");
    const float prune_fraction = float(ctx.param<double>("prune_fraction"));
    double seconds_transport = 0, seconds_solve = 0, rays_traced = 0;
    size_t no_signal = 0, dim = 0;

    // One round: transport of the candidate set, solve, prune ("no signal", then dim), re-solve.
    struct Round {
      std::vector<uint32_t> triangles;
      std::vector<Vec3f> le;
      std::vector<uint8_t> active;
      TransportMatrix T;
    };
    auto run_round = [&](std::vector<uint32_t> tris, const std::vector<Vec3f>& init, bool compare) {
      Round r;
      r.triangles = std::move(tris);
      auto t0 = Clock::now();
      EmitterGeometry em(scene->mesh, r.triangles);
      ctx.progress(0.05, "transport of " + std::to_string(pts.size()) + " pixels, " + std::to_string(r.triangles.size()) +
                             " emitter candidates");
      EmitterReflection reflection = emitter_reflection(rays, em, *slf, *field, reflection_samples, ctx.seed() ^ 0x5bd1e995u);
      r.T = build_transport(rays, em, *slf, pts, spp, ctx.seed(), &reflection);
      seconds_transport += since(t0);
      rays_traced += double(pts.size()) * spp * 2;  // NEE shadow ray + BRDF ray per sample
      rays_traced += double(r.triangles.size()) * 2 * reflection_samples;  // the reflection estimate
      ctx.check_cancelled();
      auto sig = emitter_signal(r.T);
      r.active.assign(r.triangles.size(), 0);
      for (size_t e = 0; e < r.active.size(); ++e) {
        r.active[e] = sig[e] > 0;
        no_signal += !r.active[e];
      }
      auto solve = [&](const std::string& m, const std::vector<uint8_t>& act, const std::vector<Vec3f>& start) {
        return m == "linear" ? solve_linear(r.T, pts, lo, act) : solve_iterative(r.T, pts, lo, act, start);
      };
      if (compare) {
        for (std::string m : {"linear", "iterative"}) {
          auto t = Clock::now();
          auto le = solve(m, r.active, init);
          ctx.metric(m + "_seconds", since(t));
          ctx.metric(m + "_loss", lighting_loss(r.T, pts, le, lo));
        }
      }
      auto t1 = Clock::now();
      r.le = solve(method, r.active, init);
      float strongest = 0;
      for (const Vec3f& l : r.le) strongest = std::max(strongest, max_component(l));
      const float cut = prune_fraction * strongest;
      size_t pruned = 0;
      for (size_t e = 0; e < r.le.size(); ++e)
        if (r.active[e] && !(max_component(r.le[e]) >= cut && max_component(r.le[e]) > 0)) {
          r.active[e] = 0;
          ++pruned;
        }
      if (pruned) r.le = solve(method, r.active, r.le);  // re-solve without the pruned ones
      dim += pruned;
      seconds_solve += since(t1);
      return r;
    };

    Round r = run_round(det.triangles, det.initial_radiance, ctx.param<bool>("compare"));
    std::vector<uint32_t> pruned;
    size_t grown_kept = 0;
    if (ctx.param<bool>("grow_unobserved")) {
      // Grow from the survivors of the first round (emitter_detection.h says why not from all).
      std::vector<uint32_t> kept;
      std::vector<Vec3f> kept_le;
      for (size_t e = 0; e < r.triangles.size(); ++e) {
        if (r.active[e]) {
          kept.push_back(r.triangles[e]);
          kept_le.push_back(r.le[e]);
        } else {
          pruned.push_back(r.triangles[e]);
        }
      }
      auto grown = grow_unobserved(*scene, obs, kept);
      ctx.metric("emitters_grown", double(grown.size()));
      if (!grown.empty()) {
        // Second round over kept + grown (ascending), starting from the kept emission and, for the
        // grown triangles, the kept triangles' mean of their own object.
        std::vector<uint32_t> tris;
        std::vector<Vec3f> init;
        std::map<int32_t, std::pair<Vec3f, int>> object_mean;
        for (size_t i = 0; i < kept.size(); ++i) {
          auto& m = object_mean[scene->mesh.object_id[kept[i]]];
          m.first += kept_le[i];
          m.second++;
        }
        size_t a = 0, b = 0;
        while (a < kept.size() || b < grown.size()) {
          if (b >= grown.size() || (a < kept.size() && kept[a] < grown[b])) {
            tris.push_back(kept[a]);
            init.push_back(kept_le[a++]);
          } else {
            const auto& m = object_mean[scene->mesh.object_id[grown[b]]];
            tris.push_back(grown[b++]);
            init.push_back(m.second ? m.first / float(m.second) : Vec3f(0));
          }
        }
        r = run_round(std::move(tris), init, false);
        for (size_t e = 0; e < r.triangles.size(); ++e)
          grown_kept += r.active[e] && std::binary_search(grown.begin(), grown.end(), r.triangles[e]);
      }
    }
    for (size_t e = 0; e < r.triangles.size(); ++e) {
      if (r.active[e]) {
        out->emitters.triangles.push_back(r.triangles[e]);
        out->emitters.radiance.push_back(r.le[e]);
      } else {
        pruned.push_back(r.triangles[e]);
      }
    }
    std::sort(pruned.begin(), pruned.end());
    out->pruned = std::move(pruned);
    ctx.metric("seconds_transport", seconds_transport);
    ctx.metric("seconds_solve", seconds_solve);
    ctx.metric("pixels", double(pts.size()));
    ctx.metric("rays", rays_traced);
    ctx.metric("emitters_kept", double(out->emitters.triangles.size()));
    ctx.metric("emitters_grown_kept", double(grown_kept));
    ctx.metric("pruned_no_signal", double(no_signal));
    ctx.metric("pruned_dim", double(dim));
    ctx.metric("loss", lighting_loss(r.T, pts, r.le, lo));
    if (no_signal) ctx.info(std::to_string(no_signal) + " emitter candidates receive no signal from any training pixel: pruned");
    ctx.output("emitters", out);
  };
  return def;
}

}  // namespace
IIF_REGISTER_TYPE(EmitterSet);
IIF_REGISTER_TYPE(CameraResponse);
IIF_REGISTER_NODE(make_lighting_node);
}  // namespace iif::ipt
