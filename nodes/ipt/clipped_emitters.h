// The emitters whose radiance the input images only bound from below (docs/method.md §8.5).
//
// An LDR pixel at the clip (a channel >= kSaturatedPixel) says only that the radiance is at least
// the clip's. When most of an emitter's pixels are clipped, the solve knows its colour and power
// only through the surfaces it lights, whose albedo is what the fit estimates: the lighting then
// carries an error that varies across the room (the held-out rooms' lamps at x0.6-2.8 of their
// power from LDR, x1.14 at worst from HDR), and a stage that corrects the albedo per cell under
// that lighting turns the error into albedo. HDR input has no clip: nothing is reported.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "ipt/emitter_detection.h"
#include "ipt/values.h"
#include "scene/scene.h"

namespace iif::ipt {

struct ClippedEmitter {
  int32_t object = -1;
  std::string name;            // the object's name ("object N" when the mesh has none)
  uint64_t pixels = 0;         // pixel-centre hits on the object's emitting triangles, every view
  uint64_t clipped = 0;        // of them, with a channel at the clip
};

// The objects holding an emitting triangle of `emitters` whose observed pixels are clipped in more
// than `min_fraction` of the cases, by object id. Emitters no view sees are not listed (no pixel
// bounds them either way). Empty for HDR input. A light that a few short frames (brackets) read
// below the clip is still listed when most of its pixels clip: the lighting solve weighs those
// readings like any LDR pixel, by (exposure CRF')^2, and does not get the light right from them
// (docs/results.md, "Short frames among the LDR ones": a per-view rule let the refinement run
// under the lighting the solve had got wrong on the bracketed held-out rooms).
// `obs`: observe_triangles of the scene's views (its per-triangle pixel and clipped counts).
std::vector<ClippedEmitter> clipped_emitters(const Mesh& mesh, const TriangleObservations& obs, const EmitterSet& emitters,
                                             double min_fraction = 0.5);

}  // namespace iif::ipt
