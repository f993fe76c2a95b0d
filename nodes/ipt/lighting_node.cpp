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
// Unseen surfaces (v11, `model_unseen`, default on): a BRDF ray that hits a non-emitter where
// the SLF has no reading (a surface no view saw) carries that surface's diffuse reflection of
// the emitters and the SLF under the frozen field, one more bounce, instead of 0 (the 0 was
// light the solve could explain only with brighter emitters; ipt/lighting_solve.h
// build_transport). Metric indirect_unseen_fraction: the share of those rays.
// Exposure brackets (v15; ipt/brackets.h): an LDR view 3 or more stops under the median
// exposure reads the lights, not the surfaces. Its pixels are left out of the training pixels,
// except its interior pixels on a detected light (on the training grid), which join as readings
// of that light's radiance weighed as read at the median exposure (metrics bracket_views,
// bracket_readings). v16: the readings no longer set the scale of the sparsity prior, the
// ridge and the smoothing (the images' rows do; ipt/lighting_solve.h LightingOptions): counted
// there, a few dozen readings switched off every never-observed piece. v17: the object
// smoothing of a light the brackets read is at its readings' scale, so its unread triangles
// follow the read ones.
// Residual report (v9): per object the relative residual of the training pixels under the
// solved lighting (metrics residual.<object>), a warning naming those above
// `unexplained_threshold`.
// The pipeline is ipt/lighting_pipeline.h (solve_lighting); this file binds the parameters to
// its options (iif/param_binding.h: the defaults are LightingPipelineOptions') and publishes its result.
//
// Parameters: docs/nodes.md (`iif nodes ipt.lighting`); their defaults are written once, in
//   LightingPipelineOptions (ipt/lighting_pipeline.h).
// Metrics: emitters_detected, emitters_rejected_inconsistent, emitters_grown, emitters_kept, pruned_no_signal, pruned_dim, loss, rays,
//   seconds_transport, seconds_solve (and linear_/iterative_ loss/seconds with compare), saturated_fraction,
//   emitters_grouped_by_object, unobserved_candidates / _kept / _rejected / _power (+ unobserved_power.<object>),
//   nnls_sweeps, solve_converged, residual, residual.<object>, residual_worst, objects_unexplained,
//   indirect_unseen_fraction (of the BRDF rays that hit a non-emitter: those on a surface no view saw),
//   bracket_views, bracket_readings (scenes with exposure brackets).
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "ipt/lighting_pipeline.h"
#include "ipt/node_common.h"

namespace iif::ipt {
namespace {

// The node's parameters: the pipeline's options plus the response guess it reads LDR through
// without a camera_response input (solve_lighting takes the response already built).
struct LightingNodeOptions : LightingPipelineOptions {
  double gamma = 2.2;
};

// Each parameter once: its default is the field's (LightingPipelineOptions, DetectionOptions).
const ParamBinder<LightingNodeOptions>& lighting_params() {
  using O = LightingNodeOptions;
  const auto detection = [](auto member) { return field_path(&O::detection, member); };
  static const auto params =
      ParamBinder<O>()
          .param_enum("method", &O::method, {{"linear", LightingMethod::Linear}, {"iterative", LightingMethod::Iterative}},
                      "how the emission is solved")
          .param_int("spp", &O::spp, 1, 65536, "one-bounce samples per training pixel")
          .param_int("reflection_samples", &O::reflection_samples, 0, 1 << 20,
                     "cosine rays per emitter triangle and side estimating the light emitters reflect (ipt/emitter_reflection.h); 0 = emitters carry Le only")
          .param_bool("model_unseen", &O::model_unseen,
                      "an indirect ray that hits a surface no view saw gets its diffuse reflection under the fused materials and the emitters (one more bounce, linear in Le) instead of 0 (ipt/lighting_solve.h, build_transport)")
          .param_float("ldr_threshold", detection(&DetectionOptions::ldr_threshold), 0, 1,
                       "LDR: a triangle emits when its mean pixel max channel exceeds this")
          .param_float("hdr_threshold", detection(&DetectionOptions::hdr_threshold), 0, 1e9,
                       "HDR: a triangle emits when its mean radiance max channel exceeds this")
          .param_float("min_object_fraction", detection(&DetectionOptions::min_object_fraction), 0, 1,
                       "keep an object's saturated triangles only when this fraction of its observed pixels is saturated (highlights and lit patches are not)")
          .param_bool("grow_unobserved", &O::grow_unobserved,
                      "add unobserved triangles of a detected emitter's object that touch it (e.g. a lamp's top cap)")
          .param_bool("unobserved_emitters", &O::unobserved_emitters,
                      "linear method: every object's never-observed surfaces are candidate emitters, one unknown per connected piece, under a sparsity prior (ipt/emitter_columns.h); false = the published detected emitters only, docs/method.md §6.5")
          .param_float("unobserved_sparsity", &O::unobserved_sparsity, 0, 1,
                       "a never-observed piece emits only when it alone would explain more than this fraction of the weighted squared residual the indirect light leaves (LightingOptions::sparsity)")
          .param_int("unobserved_pieces", &O::unobserved_pieces, 1, 1024,
                     "never-observed pieces per object at most (the largest; the rest join the last)")
          .param_int("max_emitter_unknowns", &O::max_emitter_unknowns, 1, 1 << 24,
                     "more detected triangles than this: one emission unknown per object instead of per triangle")
          .param_float("max_emitter_pixel_fraction", &O::max_emitter_pixel_fraction, 0, 1,
                       "detected triangles on more than this fraction of the observed pixels (a saturated input): one unknown per object; 1 = never")
          .param_float("solve_seconds", &O::solve_seconds, 0, 1e6,
                       "wall-clock budget of the node's linear solves together (their NNLS sweeps); reaching it is a warning; 0 = none")
          .param_float("unexplained_threshold", &O::unexplained_threshold, 0, 1e6,
                       "warn about the objects whose relative re-render residual under the solved lighting exceeds this (metrics residual.<object>)")
          .param_float("object_smoothing", &O::object_smoothing, 0, 1e6,
                       "linear method: pull each emitter toward its object's mean emission (x the normal matrix's mean diagonal; 0 = independent triangles)")
          .param_float("prune_fraction", &O::prune_fraction, 0, 1, "prune emitters below this fraction of the strongest")
          .param_int("iterations", &O::iterations, 1, 100000, "iterative method: Adam steps")
          .param_float("learning_rate", &O::learning_rate, 1e-6, 10, "iterative method: Adam step, relative to the initial emission")
          .param_int("max_pixels", &O::max_pixels, 0, 1LL << 40, "training pixels at most (a regular grid); 0 = all")
          .param_int("pixel_stride", &O::pixel_stride, 1, 1024, "training-pixel grid stride (at least)")
          .param_float("gamma", &O::gamma, 0.5, 5.0, "camera-response guess for LDR input without camera_response")
          .param_bool("compare", &O::compare, "run both methods and publish their losses and times");
  return params;
}

NodeDef make_lighting_node() {
  NodeSchema s("ipt.lighting", 17, "detects emitting triangles and solves their RGB emission with materials frozen");
  s.input("scene", "Scene")
      .input("gbuffers", "GBuffers", "pixel-centre hits (render.gbuffer, spp 1)")
      .input("slf", "SurfaceLightField", "indirect light")
      .input("materials", "MaterialField", "frozen base materials (fused field)")
      .optional_input("camera_response", "CameraResponse", "LDR response; default x^(1/gamma)")
      .output("emitters", "EmitterSet");
  lighting_params().declare(s);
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
    LightingNodeOptions o = lighting_params().fill(ctx);
    o.seed = ctx.seed();
    o.progress = [&ctx](double f, const std::string& m) { ctx.progress(f, m); };
    o.check_cancelled = [&ctx] { ctx.check_cancelled(); };
    const auto crf = response_for(*scene, crf_in.get(), o.gamma);
    LightingResult r = solve_lighting(*scene, *g, *slf, *field, crf, o);
    for (const auto& m : r.log) (m.level == LightingMessage::Level::Warning ? ctx.warn(m.text) : ctx.info(m.text));
    if (!r.skipped.empty()) ctx.skip(r.skipped);
    for (const auto& [name, value] : r.metrics) ctx.metric(name, value);
    ctx.output("emitters", std::move(r.emitters));
  };
  return def;
}

}  // namespace
IIF_REGISTER_TYPE(EmitterSet);
IIF_REGISTER_TYPE(CameraResponse);
IIF_REGISTER_NODE(make_lighting_node);
}  // namespace iif::ipt
