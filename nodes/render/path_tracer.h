// Unidirectional path tracer: next-event estimation over emitter triangles (power x area),
// BRDF sampling, power-heuristic MIS, Russian roulette; tile-parallel with TBB and
// deterministic for a seed (each pixel has its own random stream).
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "core/image.h"
#include "render/brdf.h"
#include "render/ray_scene.h"

namespace iif {

// Spatially varying materials, looked up at a hit.
class MaterialSource {
 public:
  virtual ~MaterialSource() = default;
  virtual BrdfParams at(const Vec3f& position, uint32_t prim, int32_t object) const = 0;
};

// Emitting triangles, each with a constant double-sided radiance.
struct Emitters {
  std::vector<uint32_t> triangles;
  std::vector<Vec3f> radiance;
  bool empty() const { return triangles.empty(); }
};

struct PathTracerOptions {
  int spp = 64;
  int max_depth = 5;        // number of bounces; 1 = direct light only
  int rr_depth = 3;         // Russian roulette from this bounce on
  uint64_t seed = 0;
  Vec3f background{0.0f};   // radiance of rays that escape (a uniform sky)
  float clamp_radiance = 0;  // > 0 clamps each sample's contribution (fireflies); 0 = unbiased
};

class PathTracer {
 public:
  PathTracer(const RayScene& rays, const MaterialSource& materials, const Emitters& emitters);
  // Linear HDR radiance image of one camera.
  Image render(const Camera& camera, const PathTracerOptions& options, int view_index = 0) const;
  // Radiance along one primary ray (for tests and custom integrators).
  Vec3f radiance(const Ray& ray, const PathTracerOptions& options, uint64_t stream) const;

 private:
  const RayScene& rays_;
  const MaterialSource& materials_;
  const Emitters& emitters_;
  std::vector<float> emitter_cdf_;   // power x area
  std::vector<int32_t> emitter_of_prim_;  // -1 for non-emitters
  std::vector<float> emitter_area_;
  float emitter_total_ = 0;
};

}  // namespace iif
