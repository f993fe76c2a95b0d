// Unidirectional path tracer: next-event estimation over emitter triangles (power x area),
// BRDF sampling, power-heuristic MIS, Russian roulette; tile-parallel with TBB and
// deterministic for a seed (each pixel has its own random stream).
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "core/image.h"
#include "core/rng.h"
#include "render/brdf.h"
#include "render/emitters.h"
#include "render/path_sampler.h"
#include "render/ray_scene.h"

namespace iif {

// Spatially varying materials, looked up at a hit.
class MaterialSource {
 public:
  virtual ~MaterialSource() = default;
  virtual BrdfParams at(const Vec3f& position, uint32_t prim, int32_t object) const = 0;
};

struct PathTracerOptions {
  int spp = 64;
  int max_depth = 5;        // number of bounces; 1 = direct light only
  int rr_depth = 3;         // Russian roulette from this bounce on
  uint64_t seed = 0;
  Vec3f background{0.0f};   // radiance of rays that escape (a uniform sky)
  float clamp_radiance = 0;  // > 0 clamps each sample's contribution (fireflies); 0 = unbiased
  // Light-sampling strategy; Mis is the renderer, the others exist to test it (they must agree).
  enum class Strategy { Mis, NeeOnly, BrdfOnly };
  Strategy strategy = Strategy::Mis;
  // Where render() draws each pixel's numbers (render/path_sampler.h). Random: independent PCG32
  // numbers, the sequence the synthetic datasets were rendered with. Sobol: the same estimator
  // with the samples of a pixel stratified (Owen-scrambled Sobol), less noise at the same spp.
  enum class Sampler { Random, Sobol };
  Sampler sampler = Sampler::Random;
};

// Rays traced by a render (closest-hit and shadow rays), for throughput measurements.
struct RenderStats {
  uint64_t closest_rays = 0;
  uint64_t shadow_rays = 0;
  uint64_t total() const { return closest_rays + shadow_rays; }
};

class PathTracer {
 public:
  PathTracer(const RayScene& rays, const MaterialSource& materials, const Emitters& emitters);
  // Linear HDR radiance image of one camera.
  // Pixel (x, y) averages options.spp box-filtered sub-pixel samples drawn from its own stream,
  // seeded by mix_seed(seed, view_index, pixel) (a PCG32 stream or a Sobol scramble, per
  // options.sampler): identical for any thread count.
  Image render(const Camera& camera, const PathTracerOptions& options, int view_index = 0,
               RenderStats* stats = nullptr) const;
  // Radiance along one primary ray (for tests and custom integrators).
  Vec3f radiance(const Ray& ray, const PathTracerOptions& options, uint64_t stream) const;
  // One path sample with the caller's numbers; counts the rays it traces into stats.
  Vec3f trace(const Ray& ray, const PathTracerOptions& options, PathSampleStream& numbers, RenderStats& stats) const;

 private:
  const RayScene& rays_;
  const MaterialSource& materials_;
  const Emitters& emitters_;
  // Next-event estimation: picks an emitter (power x area) and a uniform point on it. Returns the
  // emitted radiance and sets the direction, distance and solid-angle pdf; zero when none.
  Vec3f sample_emitter(const Vec3f& origin, float u_pick, float u1, float u2, Vec3f& wi, float& dist,
                       float& pdf) const;
  float emitter_pdf(int32_t emitter, float dist2, float cos_light) const;

  std::vector<float> emitter_cdf_;   // power x area, normalised, last entry 1
  std::vector<float> emitter_pmf_;   // probability of each emitter
  std::vector<int32_t> emitter_of_prim_;  // -1 for non-emitters
  std::vector<float> emitter_area_;
  float emitter_total_ = 0;
};

}  // namespace iif
