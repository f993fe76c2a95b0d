// Per-view G-buffer: the first surface hit of pixel-centre or jittered sub-pixel rays.
// Compact layout (struct of arrays would be similar; 32 bytes per sample here).
#pragma once
#include <cstdint>
#include <vector>

#include "render/ray_scene.h"
#include "scene/scene.h"

namespace iif {

struct GSample {
  Vec3f position;
  Vec3f normal;        // shading normal, flipped to face the camera
  int32_t prim = -1;   // -1: the ray missed
  int32_t object = -1;
  bool valid() const { return prim >= 0; }
};

struct GBuffer {
  int width = 0, height = 0, spp = 1;  // samples of pixel (x, y) are at [(y*width + x)*spp, +spp)
  std::vector<GSample> samples;
  const GSample& at(int x, int y, int s = 0) const { return samples[(size_t(y) * width + x) * spp + s]; }
};

// spp == 1 and jitter == false: one ray through each pixel centre. Otherwise spp rays per pixel at
// uniformly jittered positions, seeded by (seed, view index, pixel). Object id from the mesh.
GBuffer render_gbuffer(const RayScene& rays, const Camera& camera, int spp, bool jitter, uint64_t seed);

// All views of a scene, as one engine value.
class GBuffers final : public TypedValue<GBuffers> {
 public:
  static constexpr const char* kTypeName = "GBuffers";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "per-view first-hit position, normal, triangle and object id";
  std::vector<GBuffer> views;
  void serialize(Writer& w) const override;
  static std::shared_ptr<const GBuffers> deserialize(Reader& r);
};

}  // namespace iif
