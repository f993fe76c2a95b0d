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

// Bracket readings below the clip that make a light measured: the lighting solve weighs them as
// read at the median exposure (ipt/brackets.h), and a few dozen pin a light's colour.
constexpr uint64_t kMinReadings = 16;

// Emitting triangles no view sees that hold less than this share of the solved power do not make
// their object unmeasured: such a piece (the solve's never-observed pieces under tables, 2 % of
// the power on the tune demo) lights only its own corner, whose surfaces read unclipped, and its
// error there is the refinement's guard's to catch. Chosen on the tune demo with brackets at
// every pose: all three lights read within x1.05, the refinement skipped for its table piece
// alone (21.87 dB) or run (22.96 dB); docs/results.md, "Brackets at every pose".
constexpr double kMinUnseenPowerShare = 0.05;

// An object's unseen emitting triangles are its own light, not its seen triangles' continuation,
// when they emit more than this factor times the seen ones' mean radiance (a bright top no view
// sees over dim sides). Below it they follow the seen part, which the views read (a lamp shade's
// hidden inside). Office's uplight is such a light, yet is not caught: the solve's smoothing ties
// its hidden top to its dim sides (docs/results.md, "The readings out of the solve's scales").
constexpr double kUnseenRadianceFactor = 2.0;

struct ClippedEmitter {
  int32_t object = -1;
  std::string name;            // the object's name ("object N" when the mesh has none)
  uint64_t pixels = 0;         // pixel-centre hits on the object's emitting triangles, every view
  uint64_t clipped = 0;        // of them, with a channel at the clip
  uint64_t readings = 0;       // brackets' interior pixels on them below the clip (ipt/brackets.h)
  double power_share = 0;      // its emitting triangles' share of the solved power (area x mean radiance)
  double unseen_share = 0;     // of that, the share its emitting triangles no view sees hold
  double unseen_radiance = 0;  // mean radiance (area-weighted) of those triangles
  double seen_radiance = 0;    // and of its seen emitting triangles (0: none)
  bool unseen() const { return pixels == 0; }  // no view sees any of its emitting triangles
  // Its triangles no view sees hold a light of their own: kMinUnseenPowerShare of the power or
  // more, and either nothing of it is seen or they emit over kUnseenRadianceFactor x the seen ones.
  bool holds_unseen_light() const {
    return unseen_share >= kMinUnseenPowerShare && (unseen() || unseen_radiance > kUnseenRadianceFactor * seen_radiance);
  }
};

// The objects holding an emitting triangle of `emitters` whose observed pixels are clipped in more
// than `min_fraction` of the cases, by object id, unless brackets read the object's light below
// the clip at kMinReadings or more interior pixels (emitter_readings at stride 1): the solve
// measures it from them. An emitting object whose emitting triangles that no view sees hold
// kMinUnseenPowerShare of the solved power or more (`unseen_share`) is listed too, when none of its
// emitting triangles is seen (`unseen()`) or the unseen ones emit over kUnseenRadianceFactor times
// the seen ones (`holds_unseen_light`): that light is known only through the surfaces it lights,
// and in LDR the brightest of those, next to it, clip. Empty for HDR input, which measures every
// surface. A short frame that is no bracket (under 3 stops below the median) measures nothing:
// the solve weighs its pixels like any LDR pixel, by (exposure CRF')^2.
// `obs`: observe_triangles of the scene's views (its per-triangle pixel and clipped counts).
std::vector<ClippedEmitter> clipped_emitters(const Scene& scene, const GBuffers& gbuffers, const TriangleObservations& obs,
                                             const EmitterSet& emitters, double min_fraction = 0.5);

}  // namespace iif::ipt
