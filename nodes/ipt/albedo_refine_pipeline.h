// The per-cell albedo refinement of ipt.albedo_refine (issue 13), as a plain function: the
// objects that hold an emitter triangle are left out -> the cell grid -> the observations
// (ipt/refine_observations.h) -> the refinement, guarded by the held-out views or not
// (ipt/refine_guard.h, ipt/albedo_refine.h) -> the report, the per-object guard warnings and the
// metrics. The node file reads its parameters into AlbedoRefineOptions and publishes the
// AlbedoRefineResult (the refined field from its grid and corrections, the report); unit tests
// call refine_albedo_with_cache directly. What each option does: the node's parameters
// (ipt/albedo_refine_node.cpp).
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fusion/material_field.h"
#include "ipt/albedo_refine.h"
#include "ipt/camera_response.h"
#include "ipt/fit_guard.h"
#include "ipt/refined_albedo_field.h"
#include "ipt/transport_cache.h"
#include "ipt/values.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif::ipt {

// Defaults are the node's parameter defaults: ipt.albedo_refine declares its parameters from
// these fields (iif/param_binding.h), so they are written here only (they differ from
// ObservationOptions' in max_metallic). refine.ldr is the scene's.
struct AlbedoRefineOptions {
  RefineOptions refine;          // lambda, min_observations, iterations, clamp
  float cell_size = 0;           // 0: the scene's largest extent / resolution
  int resolution = 256;
  bool all_pixels = true;        // the node's pixels: "all" (false: "cache")
  double pixel_fraction = 1.0;
  // At most about this many observations (64 bytes and a field query each): above, the seeded
  // subset's fraction shrinks by max_observations / pixels (an info says so). The demo has 0.6 M
  // pixel-centre hits; a 200-view 640 x 320 scene has 41 M. 0 = no cap.
  size_t max_observations = size_t(1) << 22;
  float max_metallic = 0.5f;
  // The node's exclude_views as given (JSON), so that the one check here names the entry that
  // is not a view index of this scene and the valid range, whatever its JSON type.
  nlohmann::json exclude_views = nlohmann::json::array();
  bool holdout = true;
  HoldoutOptions guard;          // stride, margin, min_pixels, seed of the held-out pixel subsets
  uint64_t seed = 0;             // of the pixel_fraction subset
  // What the report's "response" names for LDR input (the connected response's source; HDR
  // input reports "identity (HDR)" whatever this says).
  std::string response_name = "gamma guess";
  std::function<void()> check_cancelled;  // optional; throws to abort (after the observations)
  // With emitters given: skip the refinement (the result's `skipped` says why) when an emitter's
  // LDR pixels are mostly clipped (ipt/clipped_emitters.h): its radiance is then known only
  // through the albedo this stage corrects.
  bool skip_clipped_lighting = true;
};

// What the node publishes.
struct AlbedoRefineResult {
  // The output field's pieces: RefinedAlbedoField(input field, grid, cells, delta).
  CellGrid grid;
  std::vector<uint64_t> cells;   // sorted; the cells whose correction the guard keeps
  std::vector<Vec3f> delta;      // beside cells
  // cell_size, observation and cell counts, losses, pixels_skipped, emitter_objects, response,
  // holdout (its verdict per object).
  nlohmann::json report;
  // observations, cells_seen, cells_refined, cells_kept, cells_changed, mean_abs_change,
  // loss_before, loss_after, holdout_observations, reverted_objects, holdout_loss_input,
  // holdout_loss_final (the node adds seconds).
  std::map<std::string, double> metrics;
  // The node publishes the warnings (one per object the guard reverted) before the infos, the
  // order it always logged them in.
  std::vector<std::string> warnings, infos;
  // Non-empty: nothing was refined (no cells), for this reason; the node passes its input through.
  std::string skipped;
};

// crf: the response the LDR pixels are read through (identity for HDR); emitters (optional):
// the objects holding one of its triangles are left at the input value. Throws
// std::invalid_argument for an exclude_views entry that is not a view index of the scene and
// for a cell size that gives too many cells.
AlbedoRefineResult refine_albedo_with_cache(const Scene& scene, const GBuffers& gbuffers, const TransportCache& cache,
                                            const MaterialField& field, const MonotoneCrf& crf,
                                            const EmitterSet* emitters, const AlbedoRefineOptions& options);

}  // namespace iif::ipt
