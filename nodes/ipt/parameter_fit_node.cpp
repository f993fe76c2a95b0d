// ipt.parameter_fit — per-object material transforms and the camera response (docs/method.md §8–9)
// -----------------------------------------------------------------------------------------
// Trains, per object, T^a (3x4), T^r and T^m (1x2) on the frozen base field means at the
// transport cache's pixels (identity init), and for LDR input the camera response (monotone by
// construction: per channel `crf_intervals` piecewise-linear pieces with softplus increments,
// initialised from the connected camera_response or x^(1/gamma)). Renders with the cache, no
// rays: L = kd D + ks S0(r) + S1(r) + Le, LDR_pred = CRF(clip(exposure L, 0, 1)); pixels that see
// an emitter are dropped. Loss: clamped LDR MSE + 1e-3 mean|r - 1| + 5e-3 mean|m| + 0.1 sum
// relu(-dCRF) (0 by construction) + 1e-3 mean(w^2). Published schedule: SGD lr 10, 3 epochs,
// batch 32768, lr x0.2 after epochs 1 and 2. `steps_per_epoch` > 0 overrides ceil(pixels/batch)
// (with few cache pixels an epoch is only a couple of steps; see docs/inverse-rendering.md).
// Default deviation: `w_roughness` is 0 (published 1e-3): on the demo scene the published weight
// pulls every rough surface the data barely constrains toward r = 1 (roughness_l2 0.048 vs 0.0063).
//
// Guard (docs/inverse-rendering.md, "The fit must not do harm"; ipt/fit_guard.h): with `holdout`
// (default on) every `holdout_stride`-th view (or, per object with fewer than
// `holdout_min_pixels` pixels there, a seeded 1-in-stride pixel subset) is kept out of the fit;
// an object keeps its fitted transform only where that lowers its held-out data loss below
// (1 - `holdout_margin`) x the fused values' loss, else it reverts to the fused values (a
// warning naming it); then, with `holdout_roughness` (default on) / `holdout_metallic` (off), a
// kept object's roughness / metallic affine stays only where it lowers that loss by the margin
// against the same transform without it (an info line names the objects set back). Plausibility warnings name objects whose fitted albedo leaves [0, 1] before
// the clamp, or whose mean roughness / metallic moves by more than the spread of their K
// candidates (optional inputs candidates + segments).
//
// Held response (`hold_measured_response`, default on; v7): a connected camera_response measured
// from the exposures (source "exposures": ipt.exposure_response, which graphs/iif.json lets decide
// only with exposure brackets) is held as it is, not fitted, and passed on with that source, so
// the next pass holds it too. The fit's pixels are the normal views' only (ipt/brackets.h); the
// dark end of the response, through which the brackets' readings of the lights are read, is
// where they say least: on the bracketed tune scenes the fitted response read the lights up to
// 30 % too bright in blue (docs/inverse-rendering.md, "Exposure brackets").
//
// Skip: HDR input needs no camera response (identity, not fitted; reported); with `pass:
// "camera_response"` the whole node skips for HDR input (ipt/node_common.h). Objects the cache
// marked diffuse keep their roughness/metallic.
//
// Outputs: materials (MaterialField kind "per_object_fit"), camera_response, report (Json:
// per-object transforms, the guard's verdicts and held-out losses, warnings).
// Metrics: pixels, dropped_emitter_pixels, loss_initial, loss_final, data_loss, steps, seconds,
//   warnings, holdout_pixels, reverted_objects, reverted_roughness, reverted_metallic, holdout_loss_fused, holdout_loss_fitted,
//   holdout_loss_final (pixel-weighted means over the held-out pixels).
// The fit is ipt/parameter_fit_pipeline.h (fit_with_cache); this file binds the parameters to
// its options (iif/param_binding.h: the defaults are ParameterFitOptions') and publishes its result.
#include <chrono>
#include <memory>
#include <stdexcept>

#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/node_common.h"
#include "ipt/parameter_fit_pipeline.h"
#include "ipt/per_object_field.h"

namespace iif::ipt {
namespace {

// The node's parameters: the fit's options plus the initial camera response's, which
// fit_with_cache takes already built.
struct ParameterFitNodeOptions : ParameterFitOptions {
  int crf_intervals = 32;  // pieces of the monotone response per channel
  double gamma = 2.2;      // initial response x^(1/gamma) without a camera_response input
  bool hold_measured_response = true;  // a connected response from the exposures is held (v7)
};

// Each parameter once: its default is the field's (ParameterFitOptions, FitOptions, HoldoutOptions).
const ParamBinder<ParameterFitNodeOptions>& parameter_fit_params() {
  using O = ParameterFitNodeOptions;
  const auto fit = [](auto member) { return field_path(&O::fit, member); };
  const auto guard = [](auto member) { return field_path(&O::guard, member); };
  const auto tint = [](auto member) { return field_path(&O::tint, member); };
  const auto baked = [](auto member) { return field_path(&O::baked, member); };
  const auto limit = [](auto member) { return field_path(&O::spread_limit, member); };
  static const auto params =
      ParamBinder<O>()
          .param_enum("optimizer", fit(&FitOptions::optimizer), {"sgd", "adam"}, "published: SGD")
          .param_float("learning_rate", fit(&FitOptions::learning_rate), 0, 1e6, "material transforms")
          .param_float("crf_learning_rate", fit(&FitOptions::crf_learning_rate), 0, 1e6,
                       "camera-response parameters")
          .param_int("epochs", fit(&FitOptions::epochs), 1, 1000, "passes")
          .param_int("batch", fit(&FitOptions::batch), 1, 1LL << 30, "pixels per step")
          .param_int("steps_per_epoch", fit(&FitOptions::steps_per_epoch), 0, 1 << 20,
                     "batches per epoch (reshuffled); 0 = ceil(pixels / batch)")
          .param_float("decay", fit(&FitOptions::decay), 0, 1, "lr multiplier after each epoch but the last")
          .param_bool("fit_crf", fit(&FitOptions::fit_crf), "fit the camera response (LDR input)")
          .param_int("crf_intervals", &O::crf_intervals, 2, 1024, "pieces of the monotone response per channel")
          .param_bool("hold_measured_response", &O::hold_measured_response,
                      "a connected camera_response measured from the exposures (source \"exposures\", "
                      "ipt.exposure_response) is held as it is, not fitted")
          .param_float("gamma", &O::gamma, 0.5, 5.0, "initial response x^(1/gamma) without camera_response")
          .param_float("w_roughness", fit(&FitOptions::w_roughness), 0, 1e3,
                       "weight of mean|r - 1| (published 1e-3; 0 by default, see docs/inverse-rendering.md)")
          .param_float("w_metallic", fit(&FitOptions::w_metallic), 0, 1e3, "weight of mean|m|")
          .param_float("w_crf", fit(&FitOptions::w_crf), 0, 1e3,
                       "weight of mean(w^2), w = CRF parameters minus their initial value")
          .param_bool("holdout", &O::holdout,
                      "hold out views (or pixels) and keep an object's fit only where it lowers their error")
          .param_int("holdout_stride", guard(&HoldoutOptions::stride), 2, 100000,
                     "one view in holdout_stride (v % stride == stride / 2) is held out")
          .param_float("holdout_margin", guard(&HoldoutOptions::margin), 0, 1,
                       "keep a fit only below (1 - margin) x the fused values' held-out loss")
          .param_int("holdout_min_pixels", guard(&HoldoutOptions::min_pixels), 1, 1LL << 30,
                     "an object with fewer pixels in the held-out views is held out by a seeded pixel subset")
          .param_bool("holdout_roughness", guard(&HoldoutOptions::guard_roughness),
                      "keep an object's fitted roughness only where it lowers the held-out error by the margin")
          .param_bool("holdout_metallic", guard(&HoldoutOptions::guard_metallic),
                      "keep an object's fitted metallic only where it lowers the held-out error by the margin")
          .param_bool("spread_limit_roughness", limit(&SpreadLimitOptions::roughness),
                      "shrink a fitted roughness whose mean change exceeds the candidates' spread to that spread")
          .param_bool("spread_limit_metallic", limit(&SpreadLimitOptions::metallic),
                      "shrink a fitted metallic whose mean change exceeds the candidates' spread to that spread")
          .param_float("spread_floor", field_path(&O::plausibility, &PlausibilityOptions::spread_floor), 0, 1,
                       "spreads below this count as this, for the limit and the warning")
          .param_bool("emitter_tint", &O::emitter_tint,
                      "choose a colour gain on the emitters' light by the held-out loss before the fit (needs holdout)")
          .param_float("tint_step", tint(&EmitterTintOptions::step), 1e-3, 1, "first step of the search, ln gain")
          .param_float("tint_max_log", tint(&EmitterTintOptions::max_log), 0, 3, "|ln(g_R/g_G)|, |ln(g_B/g_G)| at most")
          .param_int("tint_rounds", tint(&EmitterTintOptions::rounds), 1, 10, "passes over the two chroma axes")
          .param_float("tint_margin", tint(&EmitterTintOptions::margin), 0, 1,
                       "take a gain only where it lowers the held-out loss by this fraction")
          .param_int("tint_search_epochs", tint(&EmitterTintOptions::search_epochs), 0, 1000,
                     "epochs of each search fit (0: epochs)")
          .param_float("tint_max_bake", tint(&EmitterTintOptions::max_bake), 0, 3,
                       "also search the exponent b of the light's colour the priors baked into the albedo "
                       "(a0 = a chroma(E)^b) in [0, tint_max_bake]; 0: b = 0")
          .param_float("tint_bake_step", tint(&EmitterTintOptions::bake_step), 1e-3, 1, "first step of b")
          .param_bool("debake", &O::debake,
                      "take the light's colour the priors baked into the albedo out before the fit, its exponent "
                      "from the within-object regression of the albedo's chroma on the predicted irradiance's")
          .param_float("debake_max", baked(&BakedShadingOptions::max_bake), 0, 3, "the exponent at most")
          .param_float("debake_min_spread", baked(&BakedShadingOptions::min_spread), 0, 1,
                       "rms within-object ln chroma of the irradiance below which the exponent is undetermined")
          .param_int("debake_min_object_pixels", baked(&BakedShadingOptions::min_object_pixels), 1, 1LL << 30,
                     "objects with fewer fit pixels are left out of the regression")
          .param_float("debake_max_rel_error", baked(&BakedShadingOptions::max_rel_error), 0, 10,
                       "undetermined where the slope's error (the objects' spread) exceeds this share of it")
          .param_float("debake_fixed", baked(&BakedShadingOptions::fixed), 0, 3,
                       "> 0: take out this exponent instead of the regression's (still reported)");
  return params;
}

NodeDef make_parameter_fit_node() {
  NodeSchema s("ipt.parameter_fit", 7, "fits per-object material transforms and the camera response with the cache");
  s.input("scene", "Scene")
      .input("cache", "TransportCache")
      .input("materials", "MaterialField", "frozen base field")
      .optional_input("camera_response", "CameraResponse", "initial LDR response; default x^(1/gamma)")
      .optional_input("candidates", "Candidates", "with segments: per-object candidate spread for the plausibility warnings")
      .optional_input("segments", "Segments", "with candidates: which object each candidate pixel shows")
      .output("materials", "MaterialField", "kind per_object_fit: base field + per-object transforms")
      .output("camera_response", "CameraResponse", "fitted (LDR) or identity (HDR)")
      .output("report", "Json", "per-object transforms, losses, warnings");
  parameter_fit_params().declare(s);
  add_pass_param(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto t0 = std::chrono::steady_clock::now();
    register_per_object_fit_kind();
    ParameterFitNodeOptions po = parameter_fit_params().fill(ctx);
    po.fit.seed = po.guard.seed = ctx.seed();
    auto scene = ctx.require<Scene>("scene");
    auto field = ctx.require<MaterialField>("materials");
    if (skip_camera_response_pass(ctx, *scene)) {
      ctx.output("materials", field);
      ctx.output("camera_response", std::make_shared<CameraResponse>(MonotoneCrf(po.crf_intervals), false, "identity (HDR)"));
      ctx.output("report", std::make_shared<Json>(nlohmann::json{{"skipped", kCameraResponsePassSkipped}}));
      return;
    }
    auto cache = ctx.require<TransportCache>("cache");
    auto crf_in = ctx.input_as<CameraResponse>("camera_response");
    auto candidates = ctx.input_as<Candidates>("candidates");
    auto segments = ctx.input_as<Segments>("segments");
    if (bool(candidates) != bool(segments))
      throw NodeError("inputs 'candidates' and 'segments' go together (the spread needs both); connect both or neither");
    const size_t n_obj = scene->mesh.num_objects();
    const int K = po.crf_intervals;
    // A response the exposures measured (brackets: readings from 3 stops under the median up)
    // knows the dark end that the fit's pixels, the normal views' only, barely reach: held.
    const bool held = scene->ldr && crf_in && crf_in->source == kExposuresSource && po.hold_measured_response;
    if (held) {
      po.fit.fit_crf = false;
      ctx.info("the camera response was measured from the exposures: held as it is, not fitted (hold_measured_response)");
    }
    // The connected curve as it is where it has the fit's pieces (v7; before, always re-fitted from
    // its table, a needless approximation), else re-fitted to them.
    MonotoneCrf crf0 = !scene->ldr                        ? MonotoneCrf(K)
                       : crf_in && crf_in->crf.intervals() == K ? crf_in->crf
                       : crf_in                               ? MonotoneCrf::from_table(crf_in->table(), K)
                                                              : MonotoneCrf::gamma(float(po.gamma), K);
    std::unique_ptr<CandidateSpread> spread;
    if (candidates) {
      try {
        spread = std::make_unique<CandidateSpread>(candidate_spread(*candidates, *segments, n_obj));
      } catch (const std::invalid_argument& e) {
        throw NodeError(std::string("inputs candidates/segments: ") + e.what());
      }
    }

    ParameterFitResult fit;
    try {
      fit = fit_with_cache(*scene, *cache, *field, crf0, spread.get(), po);
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());  // a cache of another scene
    }
    for (const auto& m : fit.infos) ctx.info(m);
    for (const auto& w : fit.warnings) ctx.warn(w);
    for (const auto& [name, value] : fit.metrics) ctx.metric(name, value);
    ctx.metric("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ctx.output("materials", std::make_shared<PerObjectFitField>(field, fit.params.object));
    const std::string source = !scene->ldr ? "identity (HDR)" : held ? kExposuresSource : fit.crf_fitted ? "fit" : "initial";
    ctx.output("camera_response", std::make_shared<CameraResponse>(fit.params.crf, fit.crf_fitted || held, source));
    ctx.output("report", std::make_shared<Json>(std::move(fit.report)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_parameter_fit_node);
}  // namespace iif::ipt
