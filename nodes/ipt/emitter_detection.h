// Emitter detection (METHOD §5): per triangle, the mean of the pixels whose centre ray hits it.
// LDR: a triangle emits when the maximum channel of its mean pixel value exceeds 0.99
// (saturated). HDR: when the maximum channel of its mean radiance exceeds a threshold.
#pragma once
#include <cstdint>
#include <vector>

#include "ipt/camera_response.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif::ipt {

struct TriangleObservations {
  std::vector<Vec3f> mean_pixel;     // mean image value (LDR bytes / 255, or HDR)
  std::vector<Vec3f> mean_radiance;  // mean linear radiance (inverse CRF / exposure for LDR)
  std::vector<uint32_t> count;
};

TriangleObservations observe_triangles(const Scene& scene, const GBuffers& gbuffers, const MonotoneCrf& crf);

struct DetectionOptions {
  float ldr_threshold = 0.99f;
  float hdr_threshold = 1.0f;  // radiance; diffuse surfaces under typical indoor light stay well below
  uint32_t min_pixels = 1;
};

struct DetectedEmitters {
  std::vector<uint32_t> triangles;
  std::vector<Vec3f> initial_radiance;  // the triangles' mean observed radiance (a lower bound for LDR)
};

DetectedEmitters detect_emitters(const Scene& scene, const TriangleObservations& obs, const DetectionOptions& o);

}  // namespace iif::ipt
