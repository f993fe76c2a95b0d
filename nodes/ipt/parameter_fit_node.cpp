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
// warning naming it). Plausibility warnings name objects whose fitted albedo leaves [0, 1] before
// the clamp, or whose mean roughness / metallic moves by more than the spread of their K
// candidates (optional inputs candidates + segments).
//
// Skip: HDR input needs no camera response (identity, not fitted; reported); with `pass:
// "camera_response"` the whole node skips for HDR input (ipt/node_common.h). Objects the cache
// marked diffuse keep their roughness/metallic.
//
// Outputs: materials (MaterialField kind "per_object_fit"), camera_response, report (Json:
// per-object transforms, the guard's verdicts and held-out losses, warnings).
// Metrics: pixels, dropped_emitter_pixels, loss_initial, loss_final, data_loss, steps, seconds,
//   warnings, holdout_pixels, reverted_objects, holdout_loss_fused, holdout_loss_fitted,
//   holdout_loss_final (pixel-weighted means over the held-out pixels).
#include <chrono>
#include <sstream>

#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/fit_guard.h"
#include "ipt/node_common.h"
#include "ipt/per_object_field.h"
#include "ipt/transport_cache.h"

namespace iif::ipt {
namespace {

NodeDef make_parameter_fit_node() {
  NodeSchema s("ipt.parameter_fit", 2, "fits per-object material transforms and the camera response with the cache");
  s.input("scene", "Scene")
      .input("cache", "TransportCache")
      .input("materials", "MaterialField", "frozen base field")
      .optional_input("camera_response", "CameraResponse", "initial LDR response; default x^(1/gamma)")
      .optional_input("candidates", "Candidates", "with segments: per-object candidate spread for the plausibility warnings")
      .optional_input("segments", "Segments", "with candidates: which object each candidate pixel shows")
      .output("materials", "MaterialField", "kind per_object_fit: base field + per-object transforms")
      .output("camera_response", "CameraResponse", "fitted (LDR) or identity (HDR)")
      .output("report", "Json", "per-object transforms, losses, warnings")
      .param_enum("optimizer", "sgd", {"sgd", "adam"}, "published: SGD")
      .param_float("learning_rate", 10, 0, 1e6, "material transforms")
      .param_float("crf_learning_rate", 10, 0, 1e6, "camera-response parameters")
      .param_int("epochs", 3, 1, 1000, "passes")
      .param_int("batch", 32768, 1, 1LL << 30, "pixels per step")
      .param_int("steps_per_epoch", 200, 0, 1 << 20, "batches per epoch (reshuffled); 0 = ceil(pixels / batch)")
      .param_float("decay", 0.2, 0, 1, "lr multiplier after each epoch but the last")
      .param_bool("fit_crf", true, "fit the camera response (LDR input)")
      .param_int("crf_intervals", 32, 2, 1024, "pieces of the monotone response per channel")
      .param_float("gamma", 2.2, 0.5, 5.0, "initial response x^(1/gamma) without camera_response")
      .param_float("w_roughness", 0.0, 0, 1e3, "weight of mean|r - 1| (published 1e-3; 0 by default, see docs/inverse-rendering.md)")
      .param_float("w_metallic", 5e-3, 0, 1e3, "weight of mean|m|")
      .param_float("w_crf", 1e-3, 0, 1e3, "weight of mean(w^2), w = CRF parameters minus their initial value")
      .param_bool("holdout", true, "hold out views (or pixels) and keep an object's fit only where it lowers their error")
      .param_int("holdout_stride", 8, 2, 100000, "one view in holdout_stride (v % stride == stride / 2) is held out")
      .param_float("holdout_margin", 0.02, 0, 1, "keep a fit only below (1 - margin) x the fused values' held-out loss")
      .param_int("holdout_min_pixels", 64, 1, 1LL << 30,
                 "an object with fewer pixels in the held-out views is held out by a seeded pixel subset");
  add_pass_param(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto t0 = std::chrono::steady_clock::now();
    register_per_object_fit_kind();
    auto scene = ctx.require<Scene>("scene");
    auto field = ctx.require<MaterialField>("materials");
    if (skip_camera_response_pass(ctx, *scene)) {
      ctx.output("materials", field);
      ctx.output("camera_response", std::make_shared<CameraResponse>(MonotoneCrf(int(ctx.param<int64_t>("crf_intervals"))),
                                                                     false, "identity (HDR)"));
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
    const int L = int(cache->levels.size());

    FitOptions o;
    o.ldr = scene->ldr;
    o.fit_crf = scene->ldr && ctx.param<bool>("fit_crf");
    o.optimizer = ctx.param<std::string>("optimizer");
    o.learning_rate = ctx.param<double>("learning_rate");
    o.crf_learning_rate = ctx.param<double>("crf_learning_rate");
    o.epochs = int(ctx.param<int64_t>("epochs"));
    o.batch = size_t(ctx.param<int64_t>("batch"));
    o.steps_per_epoch = int(ctx.param<int64_t>("steps_per_epoch"));
    o.decay = ctx.param<double>("decay");
    o.w_roughness = ctx.param<double>("w_roughness");
    o.w_metallic = ctx.param<double>("w_metallic");
    o.w_crf = ctx.param<double>("w_crf");
    o.seed = ctx.seed();
    const int K = int(ctx.param<int64_t>("crf_intervals"));
    MonotoneCrf crf0 = !scene->ldr ? MonotoneCrf(K)
                       : crf_in    ? MonotoneCrf::from_table(crf_in->table(), K)
                                   : MonotoneCrf::gamma(float(ctx.param<double>("gamma")), K);
    if (!scene->ldr) ctx.info("skip: HDR input needs no camera response (identity, not fitted)");

    // Fit data: the cache's pixels minus those that see an emitter.
    FitData d;
    d.levels = cache->levels;
    d.objects = n_obj;
    d.object_specular = cache->object_specular;
    d.object_specular.resize(n_obj, 1);
    std::vector<size_t> keep;
    size_t dropped = 0;
    for (size_t i = 0; i < cache->size(); ++i) {
      if (cache->sees_emitter[i]) {
        ++dropped;
        continue;
      }
      if (cache->object[i] < 0 || size_t(cache->object[i]) >= n_obj) continue;
      keep.push_back(i);
    }
    // Base material at the kept pixels (one field query per view).
    std::vector<MaterialSample> mats(keep.size());
    for (size_t b = 0; b < keep.size();) {
      size_t e = b;
      const uint32_t v = cache->pixels[keep[b]].view;
      std::vector<Vec3f> p;
      std::vector<int32_t> ob;
      while (e < keep.size() && cache->pixels[keep[e]].view == v) {
        p.push_back(cache->position[keep[e]]);
        ob.push_back(cache->object[keep[e]]);
        ++e;
      }
      field->query(int(v), p.data(), ob.data(), p.size(), mats.data() + b);
      b = e;
    }
    std::vector<double> cos_sum(n_obj, 0), cos_n(n_obj, 0);
    for (size_t q = 0; q < keep.size(); ++q) {
      const size_t i = keep[q];
      const TrainingPixel& tp = cache->pixels[i];
      if (tp.view >= scene->views.size()) throw NodeError("cache pixel refers to view " + std::to_string(tp.view) + " the scene lacks");
      const View& view = scene->views[tp.view];
      d.object.push_back(cache->object[i]);
      d.view.push_back(tp.view);
      d.albedo.push_back(mats[q].albedo);
      d.roughness.push_back(mats[q].roughness);
      d.metallic.push_back(mats[q].metallic);
      d.D.push_back(cache->D(i));
      d.Le.push_back(Vec3f(0));  // emitter pixels are dropped
      d.observed.push_back(rgb_at(view.image, tp.x, tp.y));
      d.exposure.push_back(view.exposure > 0 ? view.exposure : 1.0f);
      for (int l = 0; l < L; ++l) d.S0.push_back(cache->S0(i, l));
      for (int l = 0; l < L; ++l) d.S1.push_back(cache->S1(i, l));
      cos_sum[cache->object[i]] += cache->cos_view[i];
      cos_n[cache->object[i]] += 1;
    }
    std::vector<float> mean_cos(n_obj, 1.0f);
    for (size_t ob = 0; ob < n_obj; ++ob)
      if (cos_n[ob] > 0) mean_cos[ob] = float(cos_sum[ob] / cos_n[ob]);

    const bool holdout = ctx.param<bool>("holdout");
    HoldoutOptions ho;
    ho.stride = int(ctx.param<int64_t>("holdout_stride"));
    ho.margin = ctx.param<double>("holdout_margin");
    ho.min_pixels = size_t(ctx.param<int64_t>("holdout_min_pixels"));
    ho.seed = ctx.seed();
    HoldoutSplit split;
    if (holdout) split = split_holdout(d, ho);

    FitReport rep;
    const FitParams fitted = fit_parameters(d, FitParams::identity(n_obj, crf0), o, rep, holdout ? &split.train : nullptr);
    std::vector<ObjectVerdict> verdicts;
    const FitParams p = holdout ? guard_fit(d, fitted, split, o, ho.margin, verdicts) : fitted;
    const auto& names = scene->mesh.object_names;

    auto warnings = diagnose_fit(d, p, o, &mean_cos);
    warnings.insert(warnings.end(), rep.warnings.begin(), rep.warnings.end());
    size_t reverted = 0, verified_pixels = 0;
    double loss_fused = 0, loss_fitted = 0, loss_final = 0;
    for (size_t ob = 0; ob < verdicts.size(); ++ob) {
      const ObjectVerdict& v = verdicts[ob];
      const double w = double(v.held_out_pixels);
      verified_pixels += v.held_out_pixels;
      loss_fused += w * v.loss_fused;
      loss_fitted += w * v.loss_fitted;
      loss_final += w * (v.kept ? v.loss_fitted : v.loss_fused);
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
    if (verified_pixels > 0) {
      loss_fused /= double(verified_pixels);
      loss_fitted /= double(verified_pixels);
      loss_final /= double(verified_pixels);
    }
    std::unique_ptr<CandidateSpread> spread;
    if (candidates) {
      try {
        spread = std::make_unique<CandidateSpread>(candidate_spread(*candidates, *segments, n_obj));
      } catch (const std::invalid_argument& e) {
        throw NodeError(std::string("inputs candidates/segments: ") + e.what());
      }
    } else {
      ctx.info("no candidates/segments connected: the roughness/metallic spread check is skipped");
    }
    auto implausible = plausibility_warnings(d, fitted, spread.get(), names, holdout ? &verdicts : nullptr);
    warnings.insert(warnings.end(), implausible.begin(), implausible.end());
    for (const auto& w : warnings) ctx.warn(w);

    nlohmann::json report;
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
      nlohmann::json j = affines(&p.object[ob * kObjectParams]);  // what the output holds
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
        if (!v.kept) j["fitted"] = affines(&fitted.object[ob * kObjectParams]);  // what was reverted
      }
      objs.push_back(std::move(j));
    }
    report["objects"] = objs;

    ctx.metric("pixels", double(d.size()));
    ctx.metric("dropped_emitter_pixels", double(dropped));
    ctx.metric("loss_initial", rep.initial.total());
    ctx.metric("loss_final", rep.final.total());
    ctx.metric("data_loss", rep.final.data);
    ctx.metric("steps", rep.steps);
    ctx.metric("warnings", double(warnings.size()));
    if (holdout) {
      ctx.metric("holdout_pixels", double(split.held_out.size()));
      ctx.metric("reverted_objects", double(reverted));
      ctx.metric("holdout_loss_fused", loss_fused);
      ctx.metric("holdout_loss_fitted", loss_fitted);
      ctx.metric("holdout_loss_final", loss_final);
    }
    ctx.metric("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ctx.output("materials", std::make_shared<PerObjectFitField>(field, p.object));
    ctx.output("camera_response",
               std::make_shared<CameraResponse>(p.crf, o.fit_crf, !scene->ldr ? "identity (HDR)" : o.fit_crf ? "fit" : "initial"));
    ctx.output("report", std::make_shared<Json>(std::move(report)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_parameter_fit_node);
}  // namespace iif::ipt
