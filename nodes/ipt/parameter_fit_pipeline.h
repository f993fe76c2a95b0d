// The parameter fit of ipt.parameter_fit (docs/method.md §8-9) on a transport cache, as a plain
// function: the fit data (the cache's pixels less those that see an emitter, the base field's
// means there) -> the held-out split (ipt/fit_guard.h) -> fit_parameters (ipt/parameter_fit.h)
// -> the guard -> diagnostics and plausibility warnings -> the report. The node file binds its
// parameters to ParameterFitOptions and publishes the ParameterFitResult (the per-object field,
// the camera response, the report); unit tests call fit_with_cache directly. What each option does:
// the node's parameters (ipt/parameter_fit_node.cpp).
#pragma once
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fusion/material_field.h"
#include "ipt/baked_shading.h"
#include "ipt/emitter_tint.h"
#include "ipt/fit_guard.h"
#include "ipt/parameter_fit.h"
#include "ipt/spread_limit.h"
#include "ipt/transport_cache.h"
#include "scene/scene.h"

namespace iif::ipt {

// Defaults are the node's parameter defaults: ipt.parameter_fit declares its parameters from
// these fields (iif/param_binding.h), so they are written here only. They differ from FitOptions'
// in w_roughness (0, published 1e-3; see the node) and steps_per_epoch (200, not ceil(pixels /
// batch)). fit.ldr is the scene's; fit.fit_crf applies to LDR input only.
struct ParameterFitOptions {
  FitOptions fit = [] {
    FitOptions f;
    f.w_roughness = 0;
    f.steps_per_epoch = 200;
    return f;
  }();
  bool holdout = true;  // hold out views (or pixels) and keep an object's fit only where it helps there
  HoldoutOptions guard;
  // After the guard: roughness / metallic moves larger than the candidates' spread are shrunk to it
  // (ipt/spread_limit.h; needs the candidates and segments, else skipped with the spread check).
  SpreadLimitOptions spread_limit;
  PlausibilityOptions plausibility;  // the warnings' thresholds; its spread_floor is the limit's too
  // Choose a colour gain on the emitters' part of the cache by the held-out loss before the fit
  // (ipt/emitter_tint.h; needs the holdout and a cache with the emitters' part). Off: on the
  // tune scenes the loss's minimum is not the emitters' true colour (the priors' baked shading
  // colour follows the light within each object; docs/inverse-rendering.md).
  bool emitter_tint = false;
  EmitterTintOptions tint;
  // Take the light's colour the priors baked into the albedo out of it before the fit, with the
  // exponent estimated by regression (ipt/baked_shading.h). Runs before the emitter-colour search;
  // use one or the other's tint.max_bake, not both.
  bool debake = false;
  BakedShadingOptions baked;
};

// What the node publishes.
struct ParameterFitResult {
  FitParams params;          // after the guard: what the output field and camera response hold
  bool crf_fitted = false;   // the response was fitted (LDR input with fit.fit_crf)
  nlohmann::json report;     // per-object transforms, the guard's verdicts, losses, warnings
  // pixels, dropped_emitter_pixels, loss_initial, loss_final, data_loss, steps, warnings,
  // spread_limited_roughness / _metallic (objects whose group the spread limit shrank), and with
  // the holdout holdout_pixels, reverted_objects, holdout_loss_fused / _fitted / _final; with the
  // emitter-colour search emitter_tint_applied, emitter_gain_r / _g / _b; shading_bake (the baked
  // shading colour's exponent taken out of the albedo: debake's regression or tint.max_bake's search,
  // 0 unless one found it) and, with debake, shading_bake_slope / _error / _spread.
  std::map<std::string, double> metrics;
  std::vector<std::string> infos, warnings;  // in order, the infos first
};

// base: the frozen base field; initial_crf: the response to start from (identity for HDR);
// spread (optional): the candidates' per-object spread for the plausibility check (null: skipped,
// an info says so). Throws std::invalid_argument for a cache pixel of a view the scene lacks.
ParameterFitResult fit_with_cache(const Scene& scene, const TransportCache& cache, const MaterialField& base,
                                  const MonotoneCrf& initial_crf, const CandidateSpread* spread,
                                  const ParameterFitOptions& options);

}  // namespace iif::ipt
