// Light-transport cache (docs/method.md §7): per training pixel (pixel-centre hit), incident light
// pre-integrated against the BRDF so that the parameter fit never traces a ray:
//   L(p) = k_d D(p) + k_s S0(p, r) + S1(p, r) + Le(p)
//   D  = int Li (n.w)/pi dw                                   (cosine sampling)
//   S0 = int Li f_spec,F=1 (1 - (1 - v.h)^5) (n.w) dw           (GGX half-vector sampling)
//   S1 = int Li f_spec,F=1 (1 - v.h)^5 (n.w) dw                 at each roughness level
// Li = the emitter's radiance where the sample ray hits an emitter, the SLF value otherwise.
// With GGX half-vector sampling, f_spec,F=1 (n.w) / pdf(w) = G(n.l, n.v, r) (v.h) / ((n.v)(n.h)):
// D cancels, which keeps S0/S1 low-noise even at roughness 0.02.
//
// Stored per pixel in half floats (42 halves: D, S0 x 6, S1 x 6, Le; RGB each). Pixels of
// objects that are diffuse in the fused field get only the roughness-1 level traced, copied to
// every level (the "no specular levels" skip): their roughness cannot move in the fit.
#pragma once
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "iif/value.h"
#include "ipt/emitter_geometry.h"
#include "ipt/surface_light_field.h"
#include "ipt/transport_cache_rays.h"
#include "ipt/training_pixels.h"
#include "render/gbuffer.h"
#include "render/ray_scene.h"
#include "render/path_tracer.h"
#include "core/rng.h"

namespace iif::ipt {

// How Li continues past the first hit (docs/method.md §7.4, alternation). Without materials: the
// emitter's radiance, else the SLF at the first hit. With materials (the fitted field, e.g.
// BakedMaterials): the path is traced on through glossy surfaces (roughness <= slf_roughness)
// by BRDF sampling with those materials, up to max_depth hits; it terminates into the SLF at the
// first rough surface (or at the last hit), and adds an emitter's radiance where it hits one.
// The SLF stands for view-averaged outgoing light, which is right for rough surfaces and wrong
// for glossy ones, where the fitted BRDF can do better.
struct PathContinuation {
  const MaterialSource* materials = nullptr;  // null: SLF at the first hit (the first pass)
  int max_depth = 5;          // hits along Li's path, the first included
  float slf_roughness = 0.6f;  // terminate into the SLF above this roughness
};

// Radiance arriving along a ray: an emitter's, else the SLF's at the first hit, else 0 (or, with
// a PathContinuation's materials, path-traced on through glossy surfaces).
// trace() does n rays at once: the rays go to Embree as 16-wide incoherent packets on the
// cache's own scene (CacheRayScene, built from rays.mesh() by the constructor); each SLF-bound
// hit's table slot is prefetched (SurfaceLightField::probe) right after its packet and read
// after the last packet, so the SLF's cache misses (random reads in a table of megabytes)
// hide behind the traversal of the following packets. Same values as operator() ray by ray,
// up to a hit exactly on a shared edge or on a voxel face (the two scenes are built apart).
class IncidentLight {
 public:
  // radiance[e]: what a ray that hits emitter e carries (its Le, or with ipt/emitter_reflection.h
  // Le + the light it reflects, for a hit on the side its normal points to); back_radiance
  // (optional): the same for hits on the other side (null: radiance for both).
  IncidentLight(const RayScene& rays, const EmitterGeometry& emitters, const std::vector<Vec3f>& radiance,
                const SurfaceLightField& slf, PathContinuation path = {},
                const std::vector<Vec3f>* back_radiance = nullptr)
      : rays_(rays), fast_(std::make_shared<const CacheRayScene>(rays.mesh())), em_(emitters), le_(radiance),
        back_(back_radiance), slf_(slf), path_(path) {}
  // One ray (no path continuation: the first-pass value).
  Vec3f operator()(const Vec3f& origin, const Vec3f& dir) const {
    Hit h = rays_.intersect(Ray{origin, dir});
    if (!h.valid) return Vec3f(0);
    int e = em_.of_prim(h.prim);
    if (e >= 0) return emitted(e, h.prim, dir);
    return slf_.lookup(origin + dir * h.t);
  }
  // rays: n rays (origins may differ); out: n radiances. rng drives the path continuation
  // (unused without materials). emitted (optional): the part of each out[i] that an emitter
  // gave (its direct hit, or the emitter a glossy path ended on); the rest is the SLF's.
  // Returns the extra rays it traced.
  uint64_t trace(const Ray* rays, size_t n, Vec3f* out, Pcg32& rng, Vec3f* emitted = nullptr) const;
  const PathContinuation& path() const { return path_; }

 private:
  // Continues a path whose ray hit a glossy non-emitter (material m) at hit h.
  // Returns the path's radiance; emitted_part receives the part an emitter gave.
  Vec3f continue_path(Ray ray, Hit h, BrdfParams m, Pcg32& rng, uint64_t& extra, Vec3f& emitted_part) const;
  Vec3f emitted(int e, uint32_t prim, const Vec3f& dir) const {
    if (!back_ || dot(rays_.triangle_normal(prim), dir) <= 0) return le_[size_t(e)];
    return (*back_)[size_t(e)];
  }
  const RayScene& rays_;
  std::shared_ptr<const CacheRayScene> fast_;  // what trace() traverses
  const EmitterGeometry& em_;
  const std::vector<Vec3f>& le_;
  const std::vector<Vec3f>* back_;
  const SurfaceLightField& slf_;
  PathContinuation path_;
};

struct CacheOptions {
  int diffuse_spp = 256;
  std::vector<float> levels{0.02f, 0.216f, 0.412f, 0.608f, 0.804f, 1.0f};  // linspace(0.02, 1, 6)
  std::vector<int> level_spp{64, 128, 128, 128, 128, 128};
  uint64_t seed = 0;
};

struct CachePoint {
  Vec3f position, normal, wo;
  int32_t prim = -1;
  bool specular = true;  // false: trace only the last (roughness 1) level
};

// One sample ray of a point's cache integrals: its direction, the accumulator it feeds
// (0 = D, 1 + l = roughness level l) and its weights (D: w0 = 1; level l: S0 += Li w0, S1 += Li w1).
struct CacheSampleRay {
  Vec3f dir;
  float w0 = 1, w1 = 0;
  int32_t slot = 0;
};

// The sample rays of point `index` (its own PCG32 stream, seeded by o.seed), in accumulation
// order; GGX samples below the horizon are not emitted (they contribute 0 and trace nothing).
// out must hold o.diffuse_spp + sum(o.level_spp) entries. Returns the number written.
size_t cache_sample_rays(const CachePoint& p, uint64_t index, const CacheOptions& o, CacheSampleRay* out);
// The same, one sample at a time (the reference of the SIMD versions, bit for bit; and the
// fallback without SSE2). cache_sample_rays runs the AVX2 version (8 lanes) where the CPU has
// AVX2, else the SSE2 version (4 lanes, also exposed for its test).
size_t cache_sample_rays_scalar(const CachePoint& p, uint64_t index, const CacheOptions& o, CacheSampleRay* out);
size_t cache_sample_rays_sse(const CachePoint& p, uint64_t index, const CacheOptions& o, CacheSampleRay* out);

// (cos, sin) of 2 pi u as cache_sample_rays computes them (exposed for its test).
void cos_sin_2pi_for_test(float u, float& c, float& s);

// Floats per pixel: D(3) + S0(3L) + S1(3L) + Le(3).
inline int cache_floats(int levels) { return 6 + 6 * levels; }

// Integrates the cache for each point into out (cache_floats(L) floats per point). Returns rays
// traced; path_rays (optional) receives those of them that continued paths (the alternation).
// emitter_part (optional): the same integrals of only the light that came from emitters (same
// layout, Le 0), so that a gain on the emitters' radiance is D + (g - 1) D_emitters without a ray.
uint64_t integrate_cache(const IncidentLight& li, const EmitterGeometry& emitters, const std::vector<Vec3f>& le,
                         const std::vector<CachePoint>& points, const CacheOptions& o, float ray_epsilon,
                         std::vector<float>& out, uint64_t* path_rays = nullptr,
                         std::vector<float>* emitter_part = nullptr);

class TransportCache final : public TypedValue<TransportCache> {
 public:
  static constexpr const char* kTypeName = "TransportCache";
  static constexpr uint32_t kTypeVersion = 2;
  static constexpr const char* kTypeDoc = "per-pixel pre-integrated diffuse/specular incident light (half floats)";

  std::vector<float> levels;
  int stride = 1;                    // training-pixel grid stride
  std::vector<TrainingPixel> pixels;
  std::vector<int32_t> object, prim;
  std::vector<Vec3f> position;
  std::vector<float> cos_view;           // n . wo (grazing-angle diagnostics)
  std::vector<uint8_t> sees_emitter;     // the pixel's own triangle emits
  std::vector<uint8_t> object_specular;  // per object: all levels traced
  std::vector<uint16_t> data;            // half bits, cache_floats(levels) per pixel
  // The part of D, S0, S1 that came from emitters, laid out as data (Le 0); empty when not
  // recorded. The rest came from the SLF, so a per-channel gain g on every emitter's radiance
  // turns D into D + (g - 1) D_emitters (the fit's emitter-colour search, ipt/emitter_tint.h).
  std::vector<uint16_t> emitter_data;
  uint64_t rays = 0;

  size_t size() const { return pixels.size(); }
  int floats_per_pixel() const { return cache_floats(int(levels.size())); }
  void set(size_t i, const float* values);  // converts to half
  void set_emitter_part(size_t i, const float* values);
  bool has_emitter_part() const { return !emitter_data.empty(); }
  Vec3f D(size_t i) const { return get(i, 0); }
  Vec3f S0(size_t i, int level) const { return get(i, 3 + 3 * level); }
  Vec3f S1(size_t i, int level) const { return get(i, 3 + 3 * int(levels.size()) + 3 * level); }
  Vec3f Le(size_t i) const { return get(i, 3 + 6 * int(levels.size())); }
  // The emitters' part (has_emitter_part() only).
  Vec3f D_emitters(size_t i) const { return get(emitter_data, i, 0); }
  Vec3f S0_emitters(size_t i, int level) const { return get(emitter_data, i, 3 + 3 * level); }
  Vec3f S1_emitters(size_t i, int level) const { return get(emitter_data, i, 3 + 3 * int(levels.size()) + 3 * level); }

  void serialize(Writer& w) const override;
  static std::shared_ptr<const TransportCache> deserialize(Reader& r);

 private:
  Vec3f get(size_t i, int offset) const { return get(data, i, offset); }
  Vec3f get(const std::vector<uint16_t>& halves, size_t i, int offset) const;
};

// Edge-aware denoise of the D/S0/S1 values (not Le), in image space on each view's training
// grid: a (2R+1)^2 cross-bilateral filter whose weights need the same object id and fall off
// with normal difference and relative depth difference. values: cache_floats(L) per point.
void denoise_cache(const std::vector<TrainingPixel>& pixels, int stride, const std::vector<CachePoint>& points,
                   const std::vector<int32_t>& object, const std::vector<Vec3f>& camera_origin,
                   const std::vector<std::pair<int, int>>& view_size, int levels, int radius,
                   std::vector<float>& values);

float half_to_float(uint16_t h);
uint16_t float_to_half(float f);

}  // namespace iif::ipt
