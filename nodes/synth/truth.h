// Ground-truth material maps of a synthetic view, rendered as the evaluation protocol renders
// predictions (docs/method.md §11.1): per pixel, the mean of the procedural materials over
// sub-pixel samples (misses contribute 0); object ids and the emitter mask from the pixel-centre
// ray.
//
// The truth should be the pixel's footprint average itself, not a noisy estimate of it: the
// simulated candidates are derived from these maps, so Monte-Carlo noise here would be copied
// into every candidate of the view and reward per-view methods for reproducing it. Hence the
// presets use many stratified samples (docs/synthetic-data.md, "Ground-truth sampling").
#pragma once
#include <cstdint>
#include <vector>

#include "core/image.h"
#include "render/gbuffer.h"
#include "render/ray_scene.h"
#include "synth/room.h"

namespace iif::synth {

struct ViewTruthMaps {
  Image albedo, roughness, metallic, emission;
  std::vector<int32_t> ids;      // pixel-centre object id, -1 background
  std::vector<uint8_t> emitter;  // pixel centre hits an emitting triangle
};

// Rows are traced on the fly (no per-view sample buffer), so gt_spp can be large.
ViewTruthMaps render_truth(const SynthRoom& room, const RayScene& rays, const Camera& cam, int gt_spp,
                           SubpixelPattern pattern, uint64_t seed);

}  // namespace iif::synth
