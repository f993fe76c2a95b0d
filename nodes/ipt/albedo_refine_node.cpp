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
// or only the cache's training pixels (`pixels: "cache"`), optionally a seeded `pixel_fraction`;
// above `max_observations` (4 M: 64 bytes and a field query each; a 200-view 640 x 320 scene has
// 41 M hits) the seeded subset shrinks to about that many, and an info line says so.
//
// Left at the input value: objects with an emitter triangle (`emitters` connected: their pixels
// hold Le, which the cache model of a non-emitter lacks); pixels whose input metallic exceeds
// `max_metallic` (0.5: a metal's albedo coefficient is its specular integral S0, a highlight that
// the training grid does not resolve between its pixels; 1 includes them, the model is exact at
// training pixels); views listed in `exclude_views` (e.g. the views a re-render metric compares
// against, to measure generalisation rather than fit).
//
// Skip (`skip_clipped_lighting`, default on; v3; v5 drops v4's exception for a light one view
// reads below the clip; v7: exposure brackets that read it below the clip, at kMinReadings
// interior pixels or more, measure it, since ipt.lighting v15 weighs those readings as
// measurements, and an LDR emitter no view sees is not measured; v8: unless it holds under
// kMinUnseenPowerShare of the solved power; v10: an emitter's unseen triangles count so also
// beside seen ones, where they emit over kUnseenRadianceFactor x those): with emitters connected, when
// an emitter's LDR pixels are mostly clipped, or no view sees it (ipt/clipped_emitters.h), the
// lighting is bounded, not measured, and a per-cell correction would
// absorb its error (docs/method.md §8.5): the node then passes its input field through, says why
// (status skipped) and names the emitters in its report (metric clipped_emitters). HDR input is
// never skipped.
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

#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/albedo_refine_pipeline.h"
#include "ipt/node_common.h"
#include "ipt/refined_albedo_field.h"

namespace iif::ipt {
namespace {

// The node's parameters: the refinement's options plus the response guess it reads LDR through
// without a camera_response input (refine_albedo_with_cache takes the response already built).
struct AlbedoRefineNodeOptions : AlbedoRefineOptions {
  double gamma = 2.2;
};

// Each parameter once: its default is the field's (AlbedoRefineOptions, RefineOptions, HoldoutOptions).
const ParamBinder<AlbedoRefineNodeOptions>& albedo_refine_params() {
  using O = AlbedoRefineNodeOptions;
  const auto refine = [](auto member) { return field_path(&O::refine, member); };
  const auto guard = [](auto member) { return field_path(&O::guard, member); };
  static const auto params =
      ParamBinder<O>()
          .param_float("lambda", refine(&RefineOptions::lambda), 0, 1e30,
                       "observations the input albedo counts as (regulariser); large = keep the input")
          .param_int("min_observations", refine(&RefineOptions::min_observations), 1, 1 << 30,
                     "cells with fewer informative pixels keep the input albedo")
          .param_float("cell_size", &O::cell_size, 0, 1e9, "cell edge in scene units (0: the scene's largest extent / resolution)")
          .param_int("resolution", &O::resolution, 1, 65000, "cells along the scene's largest extent when cell_size is 0")
          .param_enum("pixels", &O::all_pixels, {{"all", true}, {"cache", false}},
                      "all: every pixel-centre hit, cache values interpolated; cache: the training pixels only")
          .param_float("pixel_fraction", &O::pixel_fraction, 0, 1, "seeded subset of the pixels (1 = all)")
          .param_int("max_observations", &O::max_observations, 0, 1LL << 40,
                     "observations at most (about): above, the seeded subset shrinks to fit; 0 = no cap")
          .param_float("max_metallic", &O::max_metallic, 0, 1, "pixels whose input metallic is above this are not used")
          .param_int("iterations", refine(&RefineOptions::iterations), 1, 1000, "Gauss-Newton steps per cell and channel")
          .param_float("clamp", refine(&RefineOptions::clamp), 0.01, 1, "LDR clamp of the loss (the fit's)")
          .param_float("gamma", &O::gamma, 0.5, 5.0, "response x^(1/gamma) without camera_response")
          .param_json("exclude_views", &O::exclude_views, "view indices not used at all")
          .param_bool("holdout", &O::holdout,
                      "hold out views (or pixels) and keep an object's corrections only where they lower their error")
          .param_int("holdout_stride", guard(&HoldoutOptions::stride), 2, 100000,
                     "one view in holdout_stride (v % stride == stride / 2) is held out")
          .param_float("holdout_margin", guard(&HoldoutOptions::margin), 0, 1,
                       "keep corrections only below (1 - margin) x the input's held-out loss")
          .param_int("holdout_min_pixels", guard(&HoldoutOptions::min_pixels), 1, 1LL << 30,
                     "an object with fewer observations in the held-out views holds out a pixel subset instead")
          .param_bool("skip_clipped_lighting", &O::skip_clipped_lighting,
                      "pass the input through when an emitter's LDR pixels are mostly clipped (its radiance is then only bounded below)");
  return params;
}

NodeDef make_albedo_refine_node() {
  NodeSchema s("ipt.albedo_refine", 10, "per-cell albedo correction under the fitted lighting, regularised toward the input field");
  s.input("scene", "Scene")
      .input("gbuffers", "GBuffers", "pixel-centre hits (the cache's G-buffers)")
      .input("cache", "TransportCache")
      .input("materials", "MaterialField", "the field to refine (the parameter fit's materials)")
      .optional_input("camera_response", "CameraResponse", "the fitted response (LDR); default x^(1/gamma)")
      .optional_input("emitters", "EmitterSet", "objects with an emitter triangle are left unchanged")
      .output("materials", "MaterialField", "kind albedo_refined: input field + per-cell albedo corrections")
      .output("report", "Json", "cells refined / kept, mean |change|, losses, observation counts");
  albedo_refine_params().declare(s);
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
    AlbedoRefineNodeOptions o = albedo_refine_params().fill(ctx);
    const MonotoneCrf crf = response_for(*scene, crf_in.get(), o.gamma);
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
    const bool skipped = !r.skipped.empty();
    if (skipped) ctx.skip(r.skipped);
    for (const auto& w : r.warnings) ctx.warn(w);
    for (const auto& m : r.infos) ctx.info(m);
    for (const auto& [name, value] : r.metrics) ctx.metric(name, value);
    if (!skipped) ctx.metric("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    // Skipped: the input itself, not an empty correction of it, so downstream is the graph without this node.
    ctx.output("materials", skipped ? field
                                    : std::make_shared<RefinedAlbedoField>(field, r.grid, std::move(r.cells), std::move(r.delta)));
    ctx.output("report", std::make_shared<Json>(std::move(r.report)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_albedo_refine_node);
}  // namespace iif::ipt
