// Emitter detection (docs/method.md §6.2): per triangle, the mean of the pixels whose centre ray
// hits it. LDR: a triangle emits when the maximum channel of its mean pixel value exceeds 0.99
// (saturated). A view 3 or more stops under the median exposure (a bracket, kBracketRatio) reads
// a light below the clip: the mean is over the other views (one dark frame in four had pulled
// every light's mean under 0.99), and only a triangle that brackets alone see is judged by them,
// a channel counting as saturated where its radiance would clip at the median exposure (judging
// every triangle so made the gallery's spot-lit pedestals lights: auto-exposure keeps them under
// the clip in the views that see them). HDR: when the maximum channel of its mean radiance
// exceeds a threshold.
// Growing (grow_unobserved): a triangle no training view sees at a pixel centre cannot be
// detected from its pixels, yet it may emit: the top cap and the wall-facing sides of the demo's
// floor-lamp shade (27 of its 64 triangles) light the ceiling and the wall. The unobserved
// triangles that share a vertex with an emitter of the same object (transitively, through other
// unobserved triangles) are candidates; the lighting solve finds their emission from the light
// they throw on what the views do see, and prunes them when it is none. The lighting node grows
// from the emitters that survived the first solve's pruning, not from every saturated triangle:
// saturated highlights and brightly lit diffuse faces (the demo's chair seat) are detected too,
// and growing from them added 105 triangles whose NEE samples diluted the real lights'.
#pragma once
#include <cstdint>
#include <vector>

#include "ipt/brackets.h"
#include "ipt/camera_response.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif::ipt {

struct TriangleObservations {
  // Mean image value (LDR bytes / 255, or HDR) over the views that are no bracket (kBracketRatio);
  // of a triangle only brackets see, over them, a channel whose radiance would clip at the median
  // exposure counting as 1.
  std::vector<Vec3f> mean_pixel;
  std::vector<Vec3f> mean_radiance;  // mean linear radiance (inverse CRF / exposure for LDR)
  std::vector<uint32_t> count;
  // Per triangle: of its LDR pixels, those with a channel at or above kSaturatedPixel, as read (0 for
  // HDR input): how much of an emitter is only bounded below (ipt/clipped_emitters.h).
  std::vector<uint32_t> clipped;
  // Over every valid pixel of every view: how many, and how many LDR pixels have a channel at or
  // above kSaturatedPixel (0 for HDR input). Most of them saturated means the exposure is lost:
  // emission cannot be told from lit surfaces (the lighting node warns).
  uint64_t pixels = 0, saturated = 0;
};

TriangleObservations observe_triangles(const Scene& scene, const GBuffers& gbuffers, const MonotoneCrf& crf);

struct DetectionOptions {
  float ldr_threshold = 0.99f;
  float hdr_threshold = 1.0f;  // radiance; diffuse surfaces under typical indoor light stay well below
  uint32_t min_pixels = 1;
  // Object consistency: emission belongs to a light's object as a whole, while highlights and
  // brightly lit patches saturate a few triangles of an otherwise dark object (the demo's metal
  // sphere, book spines, a chair seat). An object's detections are kept only when at least this
  // fraction of the pixels that see the object fall on detected triangles; 0 keeps every one.
  float min_object_fraction = 0.0f;
};

struct DetectedEmitters {
  std::vector<uint32_t> triangles;
  std::vector<Vec3f> initial_radiance;  // the triangles' mean observed radiance (a lower bound for LDR)
  size_t rejected_inconsistent = 0;      // saturated triangles dropped by min_object_fraction
};

DetectedEmitters detect_emitters(const Scene& scene, const TriangleObservations& obs, const DetectionOptions& o);

// The unobserved triangles (count 0 in obs) reachable from `emitters` through shared vertices
// within one object (see above), ascending; none of `emitters` itself.
std::vector<uint32_t> grow_unobserved(const Scene& scene, const TriangleObservations& obs,
                                      const std::vector<uint32_t>& emitters);

}  // namespace iif::ipt
