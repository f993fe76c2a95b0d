// The pixels the albedo refinement (ipt/albedo_refine.h) fits to, one RefineObservation each:
// every valid pixel-centre G-buffer hit (or only the transport cache's training pixels), with
// the cache's D / S0 / S1 at that pixel and the input field's material there.
//
// Between training pixels the cache values are interpolated bilinearly from the (up to) four
// surrounding training pixels of the same view that show the same object, face the same way
// (n . n' >= 0.9) and lie on the same plane (distance <= 2% of the camera distance): incident
// light varies slowly over a surface while the albedo carries the texture, so the stride-s
// cache grid serves the full-resolution pixels. A pixel without such a neighbour is not used.
#pragma once
#include <cstdint>
#include <vector>

#include "fusion/material_field.h"
#include "ipt/albedo_refine.h"
#include "ipt/refined_albedo_field.h"
#include "ipt/transport_cache.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif::ipt {

struct ObservationOptions {
  bool all_pixels = true;        // false: only the cache's training pixels (no interpolation)
  double pixel_fraction = 1.0;   // keep a seeded subset of the pixels
  uint64_t seed = 0;
  float max_metallic = 1.0f;     // pixels whose input metallic is above this are not used
  std::vector<uint8_t> view_used;  // per view (empty: all); 0 = the view is not used
  std::vector<uint8_t> object_skipped;  // per object (empty: none); 1 = not refined (e.g. emitters)
};

struct ObservationCounts {
  size_t used = 0;
  size_t skipped_object = 0;    // an object left at the input value (emitters)
  size_t skipped_metallic = 0;  // metallic above max_metallic
  size_t no_cache = 0;          // no usable cache neighbour
  size_t outside_grid = 0;
};

// The grid over the bounding box of the mesh, cells of `cell_size` (<= 0: the largest extent /
// resolution; 256 is the surface light field's default resolution).
CellGrid refine_grid(const Mesh& mesh, float cell_size, int resolution = 256);

// Observations sorted by cell (then view, then pixel: independent of threads).
std::vector<RefineObservation> gather_observations(const Scene& scene, const GBuffers& gbuffers,
                                                   const TransportCache& cache, const MaterialField& field,
                                                   const CellGrid& grid, const ObservationOptions& o,
                                                   ObservationCounts& counts);

}  // namespace iif::ipt
