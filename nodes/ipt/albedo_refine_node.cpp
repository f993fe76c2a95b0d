// ipt.albedo_refine — per-cell albedo refinement under the fitted lighting (optional stage)
// -----------------------------------------------------------------------------------------
// After the parameter fit, textured and small objects keep re-render error that 16 numbers per
// object cannot fix. This node fits, per surface cell (a voxel of `cell_size`, kept apart per
// object; 0: the scene extent / `resolution`) and channel, one additive albedo correction d to
// the pixels that see the cell, with the cache's incident light and the fitted camera response,
// regularised toward the input field:
//   min_d  sum_pixels (clamp(CRF(e (clamp(a + d) K + S)), 0, 0.9) - clamp(I, 0, 0.9))^2
//          + lambda * mean(J^2) * d^2
// K = (1 - m) D + m S0(r), S = 0.04 (1 - m) S0(r) + S1(r): the fit's cache model, linear in the
// albedo (ipt/albedo_refine.h; Gauss-Newton through the response, exact in one step for HDR).
// `lambda` is the number of observations the input value counts as; cells with fewer than
// `min_observations` pixels keep it. The observations are every valid pixel-centre hit
// (`pixels: "all"`, the cache values interpolated between training pixels, ipt/refine_observations.h)
// or only the cache's training pixels (`pixels: "cache"`), optionally a seeded `pixel_fraction`.
//
// Left at the input value: objects with an emitter triangle (`emitters` connected: their pixels
// hold Le, which the cache model of a non-emitter lacks); pixels whose input metallic exceeds
// `max_metallic` (0.5: a metal's albedo coefficient is its specular integral S0, a highlight that
// the training grid does not resolve between its pixels; 1 includes them, the model is exact at
// training pixels); views listed in `exclude_views` (e.g. the views a re-render metric compares
// against, to measure generalisation rather than fit).
//
// Guard (`holdout`, default on; ipt/refine_guard.h): the views (or, per object with fewer than
// `holdout_min_pixels` observations there, a seeded pixel subset) that the parameter fit holds
// out are kept out of the refinement too; an object keeps its corrections only where they lower
// the data loss of its held-out observations below (1 - `holdout_margin`) x the input's, else
// all its cells go back to the input value and the node warns, naming the object.
//
// Output: materials (MaterialField kind "albedo_refined": the input field + the per-cell
// corrections; consumed like the fit's materials), report (Json). Metrics: observations,
// cells_seen, cells_refined, cells_kept, cells_changed, mean_abs_change, loss_before,
// loss_after, holdout_observations, reverted_objects, holdout_loss_input, holdout_loss_final,
// seconds. Deterministic for a fixed seed (observations sorted by cell, view, pixel).
// The refinement is ipt/albedo_refine_pipeline.h (refine_albedo_with_cache); this file reads the
// parameters into its options and publishes its result.
#include <chrono>
#include <memory>
#include <stdexcept>

#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/albedo_refine_pipeline.h"
#include "ipt/node_common.h"
#include "ipt/refined_albedo_field.h"

namespace iif::ipt {
namespace {

NodeDef make_albedo_refine_node() {
  NodeSchema s("ipt.albedo_refine", 2, "per-cell albedo correction under the fitted lighting, regularised toward the input field");
  s.input("scene", "Scene")
      .input("gbuffers", "GBuffers", "pixel-centre hits (the cache's G-buffers)")
      .input("cache", "TransportCache")
      .input("materials", "MaterialField", "the field to refine (the parameter fit's materials)")
      .optional_input("camera_response", "CameraResponse", "the fitted response (LDR); default x^(1/gamma)")
      .optional_input("emitters", "EmitterSet", "objects with an emitter triangle are left unchanged")
      .output("materials", "MaterialField", "kind albedo_refined: input field + per-cell albedo corrections")
      .output("report", "Json", "cells refined / kept, mean |change|, losses, observation counts")
      .param_float("lambda", 4.0, 0, 1e30, "observations the input albedo counts as (regulariser); large = keep the input")
      .param_int("min_observations", 4, 1, 1 << 30, "cells with fewer informative pixels keep the input albedo")
      .param_float("cell_size", 0.0, 0, 1e9, "cell edge in scene units (0: the scene's largest extent / resolution)")
      .param_int("resolution", 256, 1, 65000, "cells along the scene's largest extent when cell_size is 0")
      .param_enum("pixels", "all", {"all", "cache"},
                  "all: every pixel-centre hit, cache values interpolated; cache: the training pixels only")
      .param_float("pixel_fraction", 1.0, 0, 1, "seeded subset of the pixels (1 = all)")
      .param_float("max_metallic", 0.5, 0, 1, "pixels whose input metallic is above this are not used")
      .param_int("iterations", 6, 1, 1000, "Gauss-Newton steps per cell and channel")
      .param_float("clamp", 0.9, 0.01, 1, "LDR clamp of the loss (the fit's)")
      .param_float("gamma", 2.2, 0.5, 5.0, "response x^(1/gamma) without camera_response")
      .param_json("exclude_views", nlohmann::json::array(), "view indices not used at all")
      .param_bool("holdout", true, "hold out views (or pixels) and keep an object's corrections only where they lower their error")
      .param_int("holdout_stride", 8, 2, 100000, "one view in holdout_stride (v % stride == stride / 2) is held out")
      .param_float("holdout_margin", 0.02, 0, 1, "keep corrections only below (1 - margin) x the input's held-out loss")
      .param_int("holdout_min_pixels", 64, 1, 1LL << 30,
                 "an object with fewer observations in the held-out views holds out a pixel subset instead");
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    const auto t0 = std::chrono::steady_clock::now();
    register_albedo_refined_kind();
    auto scene = ctx.require<Scene>("scene");
    auto gb = ctx.require<GBuffers>("gbuffers");
    auto cache = ctx.require<TransportCache>("cache");
    auto field = ctx.require<MaterialField>("materials");
    auto crf_in = ctx.input_as<CameraResponse>("camera_response");
    auto emitters = ctx.input_as<EmitterSet>("emitters");
    check_gbuffers(*scene, *gb, ctx);
    if (scene->ldr && !crf_in) ctx.warn("no camera_response connected: the LDR is read through x^(1/gamma)");
    const MonotoneCrf crf = response_for(*scene, crf_in.get(), ctx.param<double>("gamma"));

    AlbedoRefineOptions o;
    o.refine.clamp = float(ctx.param<double>("clamp"));
    o.refine.lambda = ctx.param<double>("lambda");
    o.refine.min_observations = size_t(ctx.param<int64_t>("min_observations"));
    o.refine.iterations = int(ctx.param<int64_t>("iterations"));
    o.cell_size = float(ctx.param<double>("cell_size"));
    o.resolution = int(ctx.param<int64_t>("resolution"));
    o.all_pixels = ctx.param<std::string>("pixels") == "all";
    o.pixel_fraction = ctx.param<double>("pixel_fraction");
    o.max_metallic = float(ctx.param<double>("max_metallic"));
    o.exclude_views = ctx.params().at("exclude_views");
    o.holdout = ctx.param<bool>("holdout");
    o.guard.stride = int(ctx.param<int64_t>("holdout_stride"));
    o.guard.margin = ctx.param<double>("holdout_margin");
    o.guard.min_pixels = size_t(ctx.param<int64_t>("holdout_min_pixels"));
    o.guard.seed = ctx.seed();
    o.seed = ctx.seed();
    if (crf_in) o.response_name = crf_in->source;
    o.check_cancelled = [&ctx] { ctx.check_cancelled(); };

    AlbedoRefineResult r;
    try {
      r = refine_albedo_with_cache(*scene, *gb, *cache, *field, crf, emitters.get(), o);
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());  // an exclude_views entry that is no view of the scene, a cell size too small
    }
    for (const auto& w : r.warnings) ctx.warn(w);
    for (const auto& m : r.infos) ctx.info(m);
    for (const auto& [name, value] : r.metrics) ctx.metric(name, value);
    ctx.metric("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ctx.output("materials", std::make_shared<RefinedAlbedoField>(field, r.grid, std::move(r.cells), std::move(r.delta)));
    ctx.output("report", std::make_shared<Json>(std::move(r.report)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_albedo_refine_node);
}  // namespace iif::ipt
