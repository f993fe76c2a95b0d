// Completing the surface light field on surfaces no view saw (docs/method.md §6.6;
// docs/inverse-rendering.md, "Completing the surface light field").
//
// The SLF holds what the views observed; a secondary ray that lands on a surface no view saw
// reads 0 there. The lighting solve models those surfaces (ipt/unseen_reflection.h), but the
// transport cache, which the parameter fit reads, used to take the 0: under the dimmer, truer
// emitters the solve found, the fit then had less light than the solve had assumed and
// brightened the albedo to make up for it. This fills the unseen voxels with the same one-bounce
// diffuse estimate the solve used, now with the solved emission known:
//   - sample points on every non-emitter triangle (`density` per voxel-face area, at least one),
//     keep those whose voxel lookup() does not answer (no reading, no fallback neighbour) and that
//     lie inside the SLF's cube;
//   - per such voxel, `samples` estimates spread over up to kPointsPerVoxel of its points, each on
//     both sides of the triangle (one NEE sample on the emitters, importance by power, and one
//     cosine ray), and keep the brighter side (the other faces into a wall or out of the room);
//   - add them as completed voxels (SurfaceLightField::completed): the observed values are
//     unchanged bit for bit.
// Deterministic for a fixed seed, independent of the thread count (one RNG stream per voxel).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "fusion/material_field.h"
#include "ipt/surface_light_field.h"
#include "ipt/values.h"
#include "scene/scene.h"

namespace iif::ipt {

struct SlfCompletionOptions {
  int samples = 32;       // estimates per completed voxel (each: both sides, one NEE + one cosine ray)
  float density = 2.0f;   // sample points per voxel-face area of a triangle (at least one per triangle)
  uint64_t seed = 0;
};

struct SlfCompletion {
  std::shared_ptr<SurfaceLightField> slf;  // the input's values plus the completed voxels
  size_t points = 0;          // sample points on non-emitter triangles
  size_t unseen_points = 0;   // of them: in the cube, on a voxel lookup() does not answer
  size_t outside_points = 0;  // of them: outside the SLF's cube (cannot be stored)
  size_t voxels = 0;          // completed voxels
  uint64_t rays = 0;
  Vec3f mean_radiance{0};     // over the completed voxels
};

inline constexpr int kPointsPerVoxel = 4;

SlfCompletion complete_slf(const Mesh& mesh, const SurfaceLightField& slf, const EmitterSet& emitters,
                           const MaterialField& materials, const SlfCompletionOptions& options);

}  // namespace iif::ipt
