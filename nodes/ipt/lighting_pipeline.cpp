#include "ipt/lighting_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iterator>
#include <map>

#include "ipt/brackets.h"
#include "ipt/emitter_columns.h"
#include "ipt/lighting_solve.h"
#include "ipt/shading_points.h"

namespace iif::ipt {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The never-observed pieces share this fraction of the NEE light samples when seen emitters are
// candidates too (SolveColumns::light_weights; only the noise depends on it).
constexpr float kUnobservedLightShare = 0.25f;
// More than this fraction of the pixels saturated: the input is said to be saturated.
constexpr double kMostOfTheScene = 0.5;

// Collects what the node publishes.
struct Publisher {
  LightingResult& r;
  void metric(const std::string& name, double v) { r.metrics[name] = v; }
  void info(std::string m) { r.log.push_back({LightingMessage::Level::Info, std::move(m)}); }
  void warn(std::string m) { r.log.push_back({LightingMessage::Level::Warning, std::move(m)}); }
};

// How well the solved lighting explains the images, per object (relative_residual_by_object):
// metrics residual.<object> and residual (all pixels), and a warning naming the objects above
// `threshold` (their light, or their material, is not what the solve assumed).
void report_residuals(Publisher& out, const Mesh& mesh, const TransportMatrix& T, const std::vector<ShadingPoint>& pts,
                      const std::vector<Vec3f>& le, const LightingOptions& lo, double threshold) {
  std::vector<int32_t> object_of(pts.size(), -1), all(pts.size(), 0);
  for (size_t p = 0; p < pts.size(); ++p)
    if (pts[p].prim >= 0 && size_t(pts[p].prim) < mesh.object_id.size()) object_of[p] = mesh.object_id[size_t(pts[p].prim)];
  const auto rel = relative_residual_by_object(T, pts, le, lo, object_of, mesh.object_names.size());
  out.metric("residual", relative_residual_by_object(T, pts, le, lo, all, 1)[0]);
  std::string unexplained;
  size_t count = 0;
  double worst = 0;
  for (size_t o = 0; o < rel.size(); ++o) {
    if (rel[o] < 0) continue;
    out.metric("residual." + mesh.object_names[o], rel[o]);
    worst = std::max(worst, rel[o]);
    if (rel[o] > threshold) {
      char part[160];
      std::snprintf(part, sizeof part, "%s%s (%.2f)", count ? ", " : "", mesh.object_names[o].c_str(), rel[o]);
      unexplained += part;
      ++count;
    }
  }
  out.metric("residual_worst", worst);
  out.metric("objects_unexplained", double(count));
  out.metric("unexplained_threshold", threshold);
  if (count)
    out.warn("the solved lighting leaves the light of " + std::to_string(count) + " object(s) unexplained (relative residual above " +
             std::to_string(threshold).substr(0, 4) + "): " + unexplained);
}

// What the brackets read of each light against what the solve made of it (ipt/brackets.h): per
// object with readings, their count (metric bracket_readings.<object>) and an info line with the
// mean radiance read, the solved radiance at those pixels, and the area-weighted mean of the
// object's solved emitters (a light's triangles the brackets do not see are solved from their
// clipped pixels and the surfaces they light). pts from `first` on are the readings.
void report_readings(Publisher& out, const Mesh& mesh, const TransportMatrix& T, const std::vector<ShadingPoint>& pts,
                     size_t first, const std::vector<Vec3f>& le, const LightingOptions& lo, const Emitters& emitters) {
  struct Sum {
    Vec3f read{0}, solved{0};
    int n = 0;
    double area = 0;
    Vec3f area_le{0};
  };
  std::map<int32_t, Sum> by_object;
  for (size_t p = first; p < pts.size() && p < T.rows(); ++p) {
    if (p >= T.sees_emitter.size() || !T.sees_emitter[p] || pts[p].prim < 0) continue;
    Sum& s = by_object[mesh.object_id[size_t(pts[p].prim)]];
    s.read += ldr_radiance(pts[p].observed, pts[p].exposure, lo.crf);
    s.solved += T.radiance(p, le);
    s.n++;
  }
  for (size_t i = 0; i < emitters.triangles.size(); ++i) {
    auto it = by_object.find(mesh.object_id[emitters.triangles[i]]);
    if (it == by_object.end()) continue;
    const double a = triangle_area(mesh, emitters.triangles[i]);
    it->second.area += a;
    it->second.area_le += emitters.radiance[i] * float(a);
  }
  for (const auto& [obj, s] : by_object) {
    const std::string name = obj >= 0 && size_t(obj) < mesh.object_names.size() ? mesh.object_names[size_t(obj)] : "(no object)";
    out.metric("bracket_readings." + name, double(s.n));
    const Vec3f read = s.read / float(s.n), solved = s.solved / float(s.n);
    const Vec3f mean = s.area > 0 ? s.area_le / float(s.area) : Vec3f(0);
    char msg[320];
    std::snprintf(msg, sizeof msg,
                  "%s: %d bracket readings, radiance (%.3g, %.3g, %.3g) read, (%.3g, %.3g, %.3g) solved there; its "
                  "emitters' area-weighted mean (%.3g, %.3g, %.3g)",
                  name.c_str(), s.n, double(read.x), double(read.y), double(read.z), double(solved.x), double(solved.y),
                  double(solved.z), double(mean.x), double(mean.y), double(mean.z));
    out.info(msg);
  }
}

// One round's candidates and what the solve made of them.
struct Round {
  SolveColumns cols;
  std::vector<UnobservedGroup> groups;
  std::vector<Vec3f> le;  // per column
  std::vector<uint8_t> active;
  TransportMatrix T;
};

// The state shared by the rounds: inputs, options and the counters the metrics report.
class Pipeline {
 public:
  Pipeline(const Scene& scene, const SurfaceLightField& slf, const MaterialField& materials,
           const LightingPipelineOptions& opt, const LightingOptions& lo, const std::vector<ShadingPoint>& pts,
           Publisher& out)
      : mesh_(scene.mesh), slf_(slf), materials_(materials), opt_(opt), lo_(lo), pts_(pts), out_(out), rays_(scene.mesh) {}

  // One round: transport of the candidate set (per triangle, then merged into its columns),
  // solve, prune ("no signal", never-observed pieces the prior kept at 0, then dim), re-solve
  // without the prior (the pieces it let through get their unshrunk emission).
  Round run(SolveColumns cols, std::vector<UnobservedGroup> round_groups, bool compare) {
    Round r;
    r.cols = std::move(cols);
    r.groups = std::move(round_groups);
    auto t0 = Clock::now();
    EmitterGeometry em(mesh_, r.cols.triangles, r.cols.light_weights(mesh_, kUnobservedLightShare));
    if (opt_.progress)
      opt_.progress(0.05, "transport of " + std::to_string(pts_.size()) + " pixels, " +
                              std::to_string(r.cols.triangles.size()) + " emitter candidates in " +
                              std::to_string(r.cols.columns()) + " unknowns");
    EmitterReflection reflection =
        emitter_reflection(rays_, em, slf_, materials_, opt_.reflection_samples, opt_.seed ^ 0x5bd1e995u);
    r.T = merge_columns(build_transport(rays_, em, slf_, pts_, opt_.spp, opt_.seed, &reflection,
                                         opt_.model_unseen ? &materials_ : nullptr), r.cols.column_of,
                        r.cols.smoothing_groups());
    seconds_transport += since(t0);
    rays_traced += double(pts_.size()) * opt_.spp * 2;  // NEE shadow ray + BRDF ray per sample
    if (r.T.unseen_modelled) rays_traced += 2.0 * double(r.T.indirect_unseen_rays);  // their NEE + cosine ray
    rays_traced += double(r.cols.triangles.size()) * 2 * opt_.reflection_samples;  // the reflection estimate
    if (opt_.check_cancelled) opt_.check_cancelled();
    const size_t C = r.cols.columns();
    LightingOptions penalised = lo_;
    penalised.sparsity = opt_.unobserved_sparsity;
    penalised.penalised.assign(C, 0);
    for (size_t c = 0; c < C; ++c) penalised.penalised[c] = r.cols.column_group[c] >= 0;
    auto sig = emitter_signal(r.T);
    r.active.assign(C, 0);
    for (size_t e = 0; e < C; ++e) {
      r.active[e] = sig[e] > 0;
      no_signal += !r.active[e] && r.cols.column_group[e] < 0;
      unobserved_rejected += !r.active[e] && r.cols.column_group[e] >= 0;
    }
    if (compare) {
      for (LightingMethod m : {LightingMethod::Linear, LightingMethod::Iterative}) {
        auto t = Clock::now();
        auto act = r.active;
        const size_t before = unobserved_rejected;
        auto le = solve(r, m, penalised, act, r.cols.init);
        unobserved_rejected = before;
        out_.metric(std::string(to_string(m)) + "_seconds", since(t));
        out_.metric(std::string(to_string(m)) + "_loss", lighting_loss(r.T, pts_, le, lo_));
      }
    }
    auto t1 = Clock::now();
    r.le = solve(r, opt_.method, penalised, r.active, r.cols.init);
    const size_t pruned = prune_dim_emitters(r.le, r.cols.column_group, opt_.prune_fraction, r.active);
    dim += pruned;
    if (pruned) r.le = solve(r, opt_.method, lo_, r.active, r.le);  // re-solve without the pruned ones (and the prior)
    seconds_solve += since(t1);
    return r;
  }

  double seconds_transport = 0, seconds_solve = 0, seconds_linear = 0, rays_traced = 0;
  size_t no_signal = 0, dim = 0, unobserved_rejected = 0;
  SolveStats all_stats;

 private:
  // Linear: with the prior and relaxed (never-observed pieces at 0 switched off in act).
  std::vector<Vec3f> solve(const Round& r, LightingMethod m, const LightingOptions& o, std::vector<uint8_t>& act,
                           const std::vector<Vec3f>& start) {
    if (m != LightingMethod::Linear) return solve_iterative(r.T, pts_, o, act, start);
    SolveStats st;
    size_t off = 0;
    LightingOptions capped = o;  // solve_seconds is the budget of all of the node's linear solves
    if (lo_.max_seconds > 0) capped.max_seconds = std::max(lo_.max_seconds - seconds_linear, 1e-6);
    auto t = Clock::now();
    auto le = solve_linear_relaxed(r.T, pts_, capped, act, &off, &st);
    seconds_linear += since(t);
    unobserved_rejected += off;
    all_stats.converged = all_stats.converged && st.converged;
    all_stats.timed_out = all_stats.timed_out || st.timed_out;
    all_stats.nnls_calls += st.nnls_calls;
    all_stats.sweeps += st.sweeps;
    return le;
  }

  const Mesh& mesh_;
  const SurfaceLightField& slf_;
  const MaterialField& materials_;
  const LightingPipelineOptions& opt_;
  const LightingOptions& lo_;
  const std::vector<ShadingPoint>& pts_;
  Publisher& out_;
  RayScene rays_;
};

}  // namespace

const char* to_string(LightingMethod m) { return m == LightingMethod::Linear ? "linear" : "iterative"; }

std::vector<std::string> LightingResult::warnings() const {
  std::vector<std::string> w;
  for (const auto& m : log)
    if (m.level == LightingMessage::Level::Warning) w.push_back(m.text);
  return w;
}

LightingResult solve_lighting(const Scene& scene, const GBuffers& gbuffers, const SurfaceLightField& slf,
                              const MaterialField& materials, const MonotoneCrf& crf,
                              const LightingPipelineOptions& opt) {
  LightingResult result;
  Publisher out{result};
  const Mesh& mesh = scene.mesh;
  LightingOptions lo;
  lo.ldr = scene.ldr;
  lo.crf = crf;
  lo.iterations = opt.iterations;
  lo.learning_rate = opt.learning_rate;
  lo.group_smoothing = opt.object_smoothing;
  lo.max_seconds = opt.solve_seconds;
  const bool linear = opt.method == LightingMethod::Linear;
  if (lo.group_smoothing > 0 && !linear)
    out.warn("object_smoothing applies to method \"linear\" only: the iterative solve ignores it");
  bool use_unobserved = opt.unobserved_emitters;
  if (use_unobserved && !linear) {
    out.warn("unobserved_emitters needs method \"linear\" (its sparsity prior): the iterative solve uses the detected emitters only");
    use_unobserved = false;
  }

  auto obs = observe_triangles(scene, gbuffers, lo.crf);
  const double saturated = obs.pixels ? double(obs.saturated) / double(obs.pixels) : 0.0;
  out.metric("saturated_fraction", saturated);
  if (saturated > kMostOfTheScene) {
    char msg[256];
    std::snprintf(msg, sizeof msg,
                  "input saturated: %.0f %% of the pixels have a channel >= %.2f, so the exposure is lost and emission "
                  "cannot be told from lit surfaces; the solved lighting (and what is fitted under it) is unreliable",
                  100.0 * saturated, double(kSaturatedPixel));
    out.warn(msg);
  }
  auto det = detect_emitters(scene, obs, opt.detection);
  out.metric("emitters_detected", double(det.triangles.size()));
  out.metric("emitters_rejected_inconsistent", double(det.rejected_inconsistent));
  uint64_t detected_pixels = 0;
  for (uint32_t t : det.triangles) detected_pixels += obs.count[t];
  const bool by_object = det.triangles.size() > opt.max_emitter_unknowns ||
                         (obs.pixels && double(detected_pixels) > opt.max_emitter_pixel_fraction * double(obs.pixels));
  out.metric("emitters_grouped_by_object", by_object ? 1 : 0);
  if (by_object)
    out.warn("detection flags " + std::to_string(det.triangles.size()) + " triangles on " +
             std::to_string(int(100.0 * double(detected_pixels) / double(std::max<uint64_t>(obs.pixels, 1)))) +
             " % of the observed pixels: one emission unknown per object instead of per triangle");
  std::vector<UnobservedGroup> groups;
  if (use_unobserved) groups = unobserved_groups(mesh, obs.count, opt.unobserved_pieces);
  out.metric("unobserved_candidates", double(groups.size()));
  if (det.triangles.empty() && groups.empty()) {
    out.warn(std::string("no emitter detected (no triangle's mean ") + (scene.ldr ? "pixel" : "radiance") +
             " exceeds the threshold): emitters too dim or not in view; the scene is lit by the SLF only");
    result.skipped = "no emitter detected: nothing to solve";
    out.metric("emitters_kept", 0);
    return result;
  }
  if (det.triangles.empty()) out.info("no emitter detected: solving for emission on the never-observed surfaces only");

  // The normal views' pixels, and the brackets' readings of the detected lights (ipt/brackets.h).
  const std::vector<uint8_t> normal = normal_views(scene);
  auto sel = select_training_pixels(gbuffers, opt.pixel_stride, opt.max_pixels, &normal);
  auto pts = make_shading_points(scene, gbuffers, sel, &materials);
  const size_t first_reading = pts.size();
  if (!normal.empty()) {
    std::vector<uint8_t> detected(mesh.triangles.size(), 0);
    for (uint32_t t : det.triangles) detected[t] = 1;
    const auto readings = emitter_readings(scene, gbuffers, detected, sel.stride);
    const float median = median_exposure(scene);
    for (ShadingPoint p : make_shading_points(scene, gbuffers, readings, nullptr)) {
      p.reading_weight = reading_weight(median, p.exposure);
      pts.push_back(p);
    }
    const size_t brackets = size_t(std::count(normal.begin(), normal.end(), uint8_t(0)));
    out.metric("bracket_views", double(brackets));
    out.metric("bracket_readings", double(readings.pixels.size()));
    out.info(std::to_string(brackets) + " bracket view(s) (" + std::to_string(int(kBracketRatio)) +
             "x or more under the median exposure): " + std::to_string(readings.pixels.size()) + " of their " +
             std::to_string(readings.valid_hits) +
             " pixels on detected lights are read as the lights' radiance (interior pixels, on the training grid); their other pixels are left out");
  }
  Pipeline rounds(scene, slf, materials, opt, lo, pts, out);

  Round r = rounds.run(make_columns(mesh, det.triangles, det.initial_radiance, by_object, groups, {}), groups, opt.compare);
  std::vector<uint32_t> pruned;
  size_t grown_kept = 0;
  if (opt.grow_unobserved) {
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
    auto grown = grow_unobserved(scene, obs, kept);
    out.metric("emitters_grown", double(grown.size()));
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
      r = rounds.run(make_columns(mesh, singles, init, by_object, next_groups, next_le), next_groups, false);
      for (size_t i = 0; i < r.cols.triangles.size(); ++i)
        grown_kept += r.active[r.cols.column_of[i]] && std::binary_search(grown.begin(), grown.end(), r.cols.triangles[i]);
    }
  }
  // The emitters: every triangle of an active column with that column's emission; the
  // never-observed pieces also reported on their own.
  EmitterSet& es = *result.emitters;
  double unobserved_power = 0;
  std::map<int32_t, double> power_by_object;
  for (size_t i = 0; i < r.cols.triangles.size(); ++i) {
    const uint32_t c = r.cols.column_of[i];
    if (r.active[c]) {
      es.emitters.triangles.push_back(r.cols.triangles[i]);
      es.emitters.radiance.push_back(r.le[c]);
    } else if (r.cols.column_group[c] < 0) {
      pruned.push_back(r.cols.triangles[i]);
    }
  }
  for (size_t c = 0; c < r.cols.columns(); ++c) {
    if (!r.active[c] || r.cols.column_group[c] < 0) continue;
    const UnobservedGroup& gr = r.groups[size_t(r.cols.column_group[c])];
    UnobservedEmitter u{gr.object, uint32_t(gr.triangles.size()), gr.area, r.le[c]};
    es.unobserved.push_back(u);
    const Vec3f p = u.power();
    const double mean_power = (double(p.x) + p.y + p.z) / 3.0;
    unobserved_power += mean_power;
    power_by_object[gr.object] += mean_power;
    char msg[256];
    std::snprintf(msg, sizeof msg, "unobserved emitter on %s: %u never-seen triangles, %.4g m^2, radiance (%.3g, %.3g, %.3g), power %.4g (2 pi radiance area)",
                  gr.object >= 0 && size_t(gr.object) < mesh.object_names.size() ? mesh.object_names[size_t(gr.object)].c_str() : "(no object)",
                  u.triangles, double(u.area), double(u.radiance.x), double(u.radiance.y), double(u.radiance.z), mean_power);
    out.info(msg);
  }
  for (const auto& [obj, pw] : power_by_object)
    if (obj >= 0 && size_t(obj) < mesh.object_names.size()) out.metric("unobserved_power." + mesh.object_names[size_t(obj)], pw);
  std::sort(pruned.begin(), pruned.end());
  pruned.erase(std::unique(pruned.begin(), pruned.end()), pruned.end());  // round 1's, listed again when nothing grew
  es.pruned = std::move(pruned);
  out.metric("seconds_transport", rounds.seconds_transport);
  out.metric("seconds_solve", rounds.seconds_solve);
  out.metric("pixels", double(pts.size()));
  out.metric("rays", rounds.rays_traced);
  out.metric("emitters_kept", double(es.emitters.triangles.size()));
  out.metric("emitters_grown_kept", double(grown_kept));
  out.metric("pruned_no_signal", double(rounds.no_signal));
  out.metric("pruned_dim", double(rounds.dim));
  out.metric("unobserved_kept", double(es.unobserved.size()));
  out.metric("unobserved_rejected", double(rounds.unobserved_rejected));
  out.metric("unobserved_power", unobserved_power);
  out.metric("nnls_sweeps", double(rounds.all_stats.sweeps));
  out.metric("solve_converged", rounds.all_stats.converged ? 1 : 0);
  out.metric("loss", lighting_loss(r.T, pts, r.le, lo));
  out.metric("indirect_unseen_fraction",
             r.T.indirect_rays ? double(r.T.indirect_unseen_rays) / double(r.T.indirect_rays) : 0.0);
  if (rounds.no_signal)
    out.info(std::to_string(rounds.no_signal) + " emitter candidates receive no signal from any training pixel: pruned");
  if (rounds.all_stats.timed_out)
    out.warn("the linear solve reached its time cap (solve_seconds): the emission is the last iterate, not converged");
  else if (!rounds.all_stats.converged)
    out.warn("the linear solve reached its sweep cap before converging: the emission is the last iterate");
  report_residuals(out, mesh, r.T, pts, r.le, lo, opt.unexplained_threshold);
  if (pts.size() > first_reading) report_readings(out, mesh, r.T, pts, first_reading, r.le, lo, es.emitters);
  return result;
}

}  // namespace iif::ipt
