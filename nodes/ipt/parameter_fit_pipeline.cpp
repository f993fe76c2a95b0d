#include "ipt/parameter_fit_pipeline.h"

#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace iif::ipt {

ParameterFitResult fit_with_cache(const Scene& scene, const TransportCache& cache, const MaterialField& field,
                                  const MonotoneCrf& crf0, const CandidateSpread* spread,
                                  const ParameterFitOptions& options) {
  ParameterFitResult result;
  const size_t n_obj = scene.mesh.num_objects();
  const int L = int(cache.levels.size());
  FitOptions o = options.fit;
  o.ldr = scene.ldr;
  o.fit_crf = scene.ldr && options.fit.fit_crf;
  if (!scene.ldr) result.infos.push_back("skip: HDR input needs no camera response (identity, not fitted)");

  // Fit data: the cache's pixels minus those that see an emitter.
  FitData d;
  d.levels = cache.levels;
  d.objects = n_obj;
  d.object_specular = cache.object_specular;
  d.object_specular.resize(n_obj, 1);
  std::vector<size_t> keep;
  size_t dropped = 0;
  for (size_t i = 0; i < cache.size(); ++i) {
    if (cache.sees_emitter[i]) {
      ++dropped;
      continue;
    }
    if (cache.object[i] < 0 || size_t(cache.object[i]) >= n_obj) continue;
    keep.push_back(i);
  }
  // Base material at the kept pixels (one field query per view).
  std::vector<MaterialSample> mats(keep.size());
  for (size_t b = 0; b < keep.size();) {
    size_t e = b;
    const uint32_t v = cache.pixels[keep[b]].view;
    std::vector<Vec3f> p;
    std::vector<int32_t> ob;
    while (e < keep.size() && cache.pixels[keep[e]].view == v) {
      p.push_back(cache.position[keep[e]]);
      ob.push_back(cache.object[keep[e]]);
      ++e;
    }
    field.query(int(v), p.data(), ob.data(), p.size(), mats.data() + b);
    b = e;
  }
  std::vector<double> cos_sum(n_obj, 0), cos_n(n_obj, 0);
  for (size_t q = 0; q < keep.size(); ++q) {
    const size_t i = keep[q];
    const TrainingPixel& tp = cache.pixels[i];
    if (tp.view >= scene.views.size())
      throw std::invalid_argument("cache pixel refers to view " + std::to_string(tp.view) + " the scene lacks");
    const View& view = scene.views[tp.view];
    d.object.push_back(cache.object[i]);
    d.view.push_back(tp.view);
    d.albedo.push_back(mats[q].albedo);
    d.roughness.push_back(mats[q].roughness);
    d.metallic.push_back(mats[q].metallic);
    d.D.push_back(cache.D(i));
    d.Le.push_back(Vec3f(0));  // emitter pixels are dropped
    d.observed.push_back(rgb_at(view.image, tp.x, tp.y));
    d.exposure.push_back(view.exposure > 0 ? view.exposure : 1.0f);
    for (int l = 0; l < L; ++l) d.S0.push_back(cache.S0(i, l));
    for (int l = 0; l < L; ++l) d.S1.push_back(cache.S1(i, l));
    if (options.emitter_tint && cache.has_emitter_part()) {
      d.D_e.push_back(cache.D_emitters(i));
      for (int l = 0; l < L; ++l) d.S0_e.push_back(cache.S0_emitters(i, l));
      for (int l = 0; l < L; ++l) d.S1_e.push_back(cache.S1_emitters(i, l));
    }
    cos_sum[cache.object[i]] += cache.cos_view[i];
    cos_n[cache.object[i]] += 1;
  }
  std::vector<float> mean_cos(n_obj, 1.0f);
  for (size_t ob = 0; ob < n_obj; ++ob)
    if (cos_n[ob] > 0) mean_cos[ob] = float(cos_sum[ob] / cos_n[ob]);

  const bool holdout = options.holdout;
  const HoldoutOptions& ho = options.guard;
  HoldoutSplit split;
  if (holdout) split = split_holdout(d, ho);

  // The baked shading colour by regression, before the emitter-colour search; each division's
  // per-object mean is folded into the output's albedo matrices below (object_debake).
  BakedShading baked;
  std::vector<Vec3f> debake(n_obj, Vec3f(1.0f));
  if (options.debake) {
    baked = estimate_baked_shading(d, options.baked);
    std::ostringstream s;
    if (baked.bake > 0) {
      d = with_emitter_tint(d, Vec3f(1.0f), baked.bake);
      debake = object_debake(d, baked.bake);
      s << "baked shading colour: exponent " << baked.bake << " (slope " << baked.slope << " +- " << baked.slope_error
        << " over " << baked.objects << " objects) taken out of the albedo";
    } else if (baked.determined) {
      s << "baked shading colour: none found (slope " << baked.slope << " +- " << baked.slope_error << ")";
    } else {
      s << "baked shading colour not determined, none taken out: " << baked.why;
    }
    result.infos.push_back(s.str());
  }

  EmitterTint tint;
  if (!options.emitter_tint)
    tint.why = "off (emitter_tint = false)";
  else if (!holdout)
    tint.why = "needs the holdout (holdout = false)";
  else
    tint = search_emitter_tint(d, split, FitParams::identity(n_obj, crf0), o, options.tint);
  if (tint.applied) {
    d = with_emitter_tint(d, tint.gain, tint.bake);
    std::ostringstream s;
    s << "emitters' colour: gain (" << tint.gain.x << ", " << tint.gain.y << ", " << tint.gain.z << ")";
    if (tint.bake > 0) s << " with the baked shading colour's exponent " << tint.bake << " taken out of the albedo";
    s << " lowers the held-out loss " << tint.loss_without << " -> " << tint.loss_with << " (" << tint.trials.size()
      << " fits)";
    result.infos.push_back(s.str());
  } else if (options.emitter_tint) {
    result.infos.push_back("emitters' colour kept as solved: " + tint.why);
  }  // off: nothing to say, the fit is the one without the search

  FitReport rep;
  const FitParams fitted = fit_parameters(d, FitParams::identity(n_obj, crf0), o, rep, holdout ? &split.train : nullptr);
  std::vector<ObjectVerdict> verdicts;
  const FitParams guarded = holdout ? guard_fit(d, fitted, split, o, ho, verdicts) : fitted;
  SpreadLimited limited;
  const FitParams p = spread ? limit_to_candidate_spread(d, guarded, *spread, options.spread_limit,
                                                             options.plausibility.spread_floor, &limited) : guarded;
  const auto& names = scene.mesh.object_names;

  auto& warnings = result.warnings;
  warnings = diagnose_fit(d, p, o, &mean_cos);
  warnings.insert(warnings.end(), rep.warnings.begin(), rep.warnings.end());
  size_t reverted = 0, verified_pixels = 0;
  double loss_fused = 0, loss_fitted = 0, loss_final = 0;
  for (size_t ob = 0; ob < verdicts.size(); ++ob) {
    const ObjectVerdict& v = verdicts[ob];
    const double w = double(v.held_out_pixels);
    verified_pixels += v.held_out_pixels;
    loss_fused += w * v.loss_fused;
    loss_fitted += w * v.loss_fitted;
    loss_final += w * v.loss_final;
    if (v.kept || rep.object_pixels[ob] + v.held_out_pixels == 0) continue;
    ++reverted;
    std::ostringstream s;
    s << object_label(ob, names) << ": ";
    if (v.held_out_pixels == 0)
      s << "no held-out pixels to check its fit on";
    else
      s << "its fit does not lower the held-out error by " << 100 * ho.margin << "% (" << v.loss_fused << " -> "
        << v.loss_fitted << " over " << v.held_out_pixels << " held-out pixels)";
    s << "; reverted to the fused values";
    warnings.push_back(s.str());
  }
  // The group tests: one info line per group naming the objects whose affine went back.
  size_t reverted_roughness = 0, reverted_metallic = 0;
  for (const auto& [group, tested, kept, count] :
       {std::make_tuple("roughness", &ObjectVerdict::roughness_tested, &ObjectVerdict::roughness_kept, &reverted_roughness),
        std::make_tuple("metallic", &ObjectVerdict::metallic_tested, &ObjectVerdict::metallic_kept, &reverted_metallic)}) {
    std::string list;
    for (size_t ob = 0; ob < verdicts.size(); ++ob)
      if (verdicts[ob].*tested && !(verdicts[ob].*kept)) {
        list += (list.empty() ? "" : ", ") + object_label(ob, names);
        ++*count;
      }
    if (!list.empty())
      result.infos.push_back(std::string("guard: the fitted ") + group + " of " + std::to_string(*count) +
                             " object(s) does not lower the held-out error by the margin and is set back to the fused "
                             "values: " + list);
  }
  if (verified_pixels > 0) {
    loss_fused /= double(verified_pixels);
    loss_fitted /= double(verified_pixels);
    loss_final /= double(verified_pixels);
  }
  if (!spread) result.infos.push_back("no candidates/segments connected: the roughness/metallic spread check is skipped");
  auto implausible =
      plausibility_warnings(d, fitted, spread, names, holdout ? &verdicts : nullptr, options.plausibility, &limited);
  warnings.insert(warnings.end(), implausible.begin(), implausible.end());

  // What the output holds. The output field applies the transforms to the raw fused albedo; with
  // the baked colour taken out, the fit's data had it divided per pixel, so each object's mean
  // division goes into its albedo matrix (a reverted object keeps the division alone).
  result.params = p;
  const std::vector<Vec3f> tint_debake = object_debake(d, tint.applied ? tint.bake : 0.0);
  for (size_t ob = 0; ob < n_obj; ++ob) debake[ob] *= tint_debake[ob];
  for (size_t ob = 0; ob < n_obj; ++ob)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) result.params.object[ob * kObjectParams + 3 * r + c] *= double(debake[ob][c]);

  nlohmann::json& report = result.report;
  report["pixels"] = d.size();
  report["dropped_emitter_pixels"] = dropped;
  report["loss_initial"] = {{"data", rep.initial.data}, {"roughness", rep.initial.roughness},
                            {"metallic", rep.initial.metallic}, {"crf", rep.initial.crf}};
  report["loss_final"] = {{"data", rep.final.data}, {"roughness", rep.final.roughness},
                          {"metallic", rep.final.metallic}, {"crf", rep.final.crf}};
  report["steps"] = rep.steps;
  report["crf_fitted"] = o.fit_crf;
  report["warnings"] = warnings;
  report["holdout"] = {{"enabled", holdout},
                       {"stride", ho.stride},
                       {"margin", ho.margin},
                       {"train_pixels", holdout ? split.train.size() : d.size()},
                       {"held_out_pixels", holdout ? split.held_out.size() : 0},
                       {"reverted_objects", reverted},
                       {"loss_fused", loss_fused},
                       {"loss_fitted", loss_fitted},
                       {"loss_final", loss_final}};
  nlohmann::json objs = nlohmann::json::array();
  auto affines = [](const double* t) {
    return nlohmann::json{{"albedo_affine", {{t[0], t[1], t[2], t[9]}, {t[3], t[4], t[5], t[10]}, {t[6], t[7], t[8], t[11]}}},
                          {"roughness_affine", {t[12], t[13]}},
                          {"metallic_affine", {t[14], t[15]}}};
  };
  for (size_t ob = 0; ob < n_obj; ++ob) {
    nlohmann::json j = affines(&result.params.object[ob * kObjectParams]);  // what the output holds
    j["object"] = ob;
    j["name"] = ob < names.size() ? names[ob] : "";
    j["pixels"] = rep.object_pixels.size() > ob ? rep.object_pixels[ob] : 0;
    j["specular_levels_traced"] = bool(d.object_specular[ob]);
    if (holdout) {
      const ObjectVerdict& v = verdicts[ob];
      const bool no_pixels = j["pixels"].get<size_t>() + v.held_out_pixels == 0;
      j["guard"] = v.kept ? "fitted" : no_pixels ? "no pixels" : "reverted";
      j["holdout_mode"] = split.object_mode[ob] == HoldoutMode::views ? "views" : "pixels";
      j["holdout_pixels"] = v.held_out_pixels;
      j["holdout_loss_fused"] = v.loss_fused;
      j["holdout_loss_fitted"] = v.loss_fitted;
      j["holdout_loss_final"] = v.loss_final;
      if (v.roughness_tested) j["roughness_guard"] = v.roughness_kept ? "fitted" : "reverted";
      if (v.metallic_tested) j["metallic_guard"] = v.metallic_kept ? "fitted" : "reverted";
      if (!v.kept || (v.roughness_tested && !v.roughness_kept) || (v.metallic_tested && !v.metallic_kept))
        j["fitted"] = affines(&fitted.object[ob * kObjectParams]);  // what was reverted, wholly or in part
    }
    objs.push_back(std::move(j));
  }
  report["objects"] = objs;
  nlohmann::json debake_json = nlohmann::json::array();
  for (const Vec3f& f : debake) debake_json.push_back({f.x, f.y, f.z});
  nlohmann::json trials = nlohmann::json::array();
  for (const EmitterTintTrial& t : tint.trials) trials.push_back({t.log_r, t.log_b, t.bake, t.held_out_loss});
  report["emitter_tint"] = {{"applied", tint.applied},
                            {"gain", {tint.gain.x, tint.gain.y, tint.gain.z}},
                            {"bake", tint.bake},
                            {"object_debake", debake_json},
                            {"held_out_loss_without", tint.loss_without},
                            {"held_out_loss_with", tint.loss_with},
                            {"why", tint.why},
                            {"trials_log_r_log_b_bake_loss", trials}};
  if (options.debake) {
    nlohmann::json slopes = nlohmann::json::array();
    for (double b : baked.object_slope) slopes.push_back(std::isfinite(b) ? nlohmann::json(b) : nlohmann::json());
    report["baked_shading"] = {{"bake", baked.bake},   {"determined", baked.determined}, {"why", baked.why},
                               {"slope", baked.slope}, {"slope_error", baked.slope_error}, {"spread", baked.spread},
                               {"pixels", baked.pixels}, {"objects", baked.objects}, {"object_slope", slopes}};
  }

  auto& metrics = result.metrics;
  metrics["pixels"] = double(d.size());
  metrics["dropped_emitter_pixels"] = double(dropped);
  metrics["loss_initial"] = rep.initial.total();
  metrics["loss_final"] = rep.final.total();
  metrics["data_loss"] = rep.final.data;
  metrics["steps"] = rep.steps;
  metrics["warnings"] = double(warnings.size());
  metrics["emitter_tint_applied"] = tint.applied ? 1.0 : 0.0;
  metrics["emitter_gain_r"] = tint.gain.x;
  metrics["emitter_gain_g"] = tint.gain.y;
  metrics["emitter_gain_b"] = tint.gain.z;
  if (holdout) {
    metrics["holdout_pixels"] = double(split.held_out.size());
    metrics["reverted_objects"] = double(reverted);
    metrics["reverted_roughness"] = double(reverted_roughness);
    metrics["reverted_metallic"] = double(reverted_metallic);
    metrics["holdout_loss_fused"] = loss_fused;
    metrics["holdout_loss_fitted"] = loss_fitted;
    metrics["holdout_loss_final"] = loss_final;  // the guard's, before the spread limit
  }
  metrics["spread_limited_roughness"] = double(limited.roughness_objects());
  metrics["spread_limited_metallic"] = double(limited.metallic_objects());
  metrics["shading_bake"] = baked.bake + (tint.applied ? tint.bake : 0.0);
  if (options.debake) {
    metrics["shading_bake_slope"] = baked.slope;
    metrics["shading_bake_error"] = baked.slope_error;
    metrics["shading_bake_spread"] = baked.spread;
  }
  result.crf_fitted = o.fit_crf;
  return result;
}

}  // namespace iif::ipt
