// The sample rays of the light-transport cache (docs/method.md §7.1): cosine-weighted hemisphere
// rays for D and GGX half-vector rays per roughness level for S0/S1, one PCG32 stream per point.
// One scalar reference and one SIMD version written against a lane type (cache_sampler_wide.inc),
// compiled for SSE2 (4 lanes) and AVX2 (8 lanes, chosen at run time); all three give the same
// bits (ipt_transport_cache_test).
#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/rng.h"
#include "ipt/cache_sampler_lanes.h"
#include "ipt/transport_cache.h"

namespace iif::ipt {

namespace {

// (cos, sin) of 2 pi u for u in [0, 1): a quarter-turn reduction and Taylor polynomials on
// [-pi/4, pi/4] (absolute error < 4e-7), inline and branch-free; libm's sincosf was a tenth
// of the cache's time. Tested against std::cos / std::sin (ipt_transport_cache_test).
inline void cos_sin_2pi(float u, float& c, float& s) {
  float t = u * 4.0f + 0.5f;
  int q = int(t);  // t >= 0.5: truncation is floor
  float a = (t - float(q) - 0.5f) * 1.57079632679f;
  float a2 = a * a;
  float sa = a * (1.0f + a2 * (-1.0f / 6 + a2 * (1.0f / 120 + a2 * (-1.0f / 5040))));
  float ca = 1.0f + a2 * (-0.5f + a2 * (1.0f / 24 + a2 * (-1.0f / 720 + a2 * (1.0f / 40320))));
  // Rotate (ca, sa) by q quarter turns without branches (a switch here mispredicts 3 times in 4):
  // odd q swaps the pair; cos is negative for q = 1, 2 and sin for q = 2, 3.
  const uint32_t odd = uint32_t(q) & 1u;
  float x = odd ? sa : ca, y = odd ? ca : sa;
  uint32_t xb, yb;
  std::memcpy(&xb, &x, 4);
  std::memcpy(&yb, &y, 4);
  xb ^= (uint32_t(q + 1) & 2u) << 30;
  yb ^= (uint32_t(q) & 2u) << 30;
  std::memcpy(&c, &xb, 4);
  std::memcpy(&s, &yb, 4);
}

}  // namespace

void cos_sin_2pi_for_test(float u, float& c, float& s) { cos_sin_2pi(u, c, s); }

// Per roughness level: alpha^2 = r^4 (r clamped like brdf.cpp), Smith-Schlick k = (r + 1)^2 / 8,
// and G1(n.v), the same for every sample of the level; shared by the scalar and SIMD samplers.
namespace {
struct GgxLevelConstants {
  float a2, k, g1v;
};
GgxLevelConstants ggx_level_constants(float level, float nv) {
  const float rough = std::clamp(std::isfinite(level) ? level : 1.0f, 0.02f, 1.0f);
  const float k = (rough + 1.0f) * (rough + 1.0f) * 0.125f;
  return {rough * rough * rough * rough, k, nv > 0 ? nv / (nv * (1.0f - k) + k) : 0.0f};
}
}  // namespace

// The same directions and weights as sample_cosine_hemisphere / sample_ggx_half / smith_G1 of
// render/brdf.h (up to the polynomial sincos), written out inline with the per-level constants
// hoisted and the three divisions of the GGX weight merged into one: sampling was ~40% of the
// Embree time before.
size_t cache_sample_rays_scalar(const CachePoint& cp, uint64_t index, const CacheOptions& o, CacheSampleRay* out) {
  const int L = int(o.levels.size());
  Pcg32 rng(o.seed, index);
  const Frame frame(cp.normal);
  size_t n = 0;
  for (int s = 0; s < o.diffuse_spp; ++s) {
    float u1 = rng.uniform(), u2 = rng.uniform();
    float r = std::sqrt(u1), c, sn;
    cos_sin_2pi(u2, c, sn);
    Vec3f local{r * c, r * sn, std::sqrt(std::max(0.0f, 1.0f - u1))};
    out[n++] = CacheSampleRay{frame.to_world(local), 1.0f, 0.0f, 0};
  }
  const float nv = dot(cp.normal, cp.wo);
  for (int l = 0; l < L; ++l) {
    if (!cp.specular && l != L - 1) continue;
    const auto [a2, k, g1v] = ggx_level_constants(o.levels[l], nv);
    for (int s = 0; s < o.level_spp[l]; ++s) {
      float u1 = rng.uniform(), u2 = rng.uniform();  // drawn even when unused: fixed stream per point
      if (nv <= 0) continue;
      // GGX half vector: cos^2(theta_h) = (1 - u) / (1 + (a^2 - 1) u).
      float cos2 = (1.0f - u1) / (1.0f + (a2 - 1.0f) * u1);
      float cos_t = std::sqrt(std::max(0.0f, cos2)), sin_t = std::sqrt(std::max(0.0f, 1.0f - cos2));
      float c, sn;
      cos_sin_2pi(u2, c, sn);
      Vec3f h = frame.to_world(Vec3f{sin_t * c, sin_t * sn, cos_t});
      float vh = dot(cp.wo, h);
      if (vh <= 0) continue;
      Vec3f wi = h * (2 * vh) - cp.wo;
      float nl = dot(cp.normal, wi), nh = dot(cp.normal, h);
      if (nl <= 0 || nh <= 0) continue;
      // f_spec,F=1 * cos / pdf with pdf = D(h) (n.h) / (4 v.h):
      // G1(n.l) G1(n.v) (v.h) / ((n.v)(n.h)), G1(n.l) = n.l / (n.l (1 - k) + k).
      float w = nl * g1v * vh / ((nl * (1.0f - k) + k) * nv * nh);
      float m = 1 - vh, m2 = m * m;
      float f = m2 * m2 * m;  // (1 - v.h)^5
      out[n++] = CacheSampleRay{wi, w * (1 - f), w * f, 1 + l};
    }
  }
  return n;
}

#if defined(IIF_CACHE_SSE)
namespace sse_lanes {
using W = Lanes4;
#include "ipt/cache_sampler_wide.inc"
}  // namespace sse_lanes

size_t cache_sample_rays_sse(const CachePoint& cp, uint64_t index, const CacheOptions& o, CacheSampleRay* out) {
  return sse_lanes::sample_rays(cp, index, o, out);
}
#else
size_t cache_sample_rays_sse(const CachePoint& cp, uint64_t index, const CacheOptions& o, CacheSampleRay* out) {
  return cache_sample_rays_scalar(cp, index, o, out);
}
#endif

#if defined(IIF_CACHE_AVX2)
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2_lanes {
using W = Lanes8;
#include "ipt/cache_sampler_wide.inc"
}  // namespace avx2_lanes
#pragma GCC pop_options
#endif

size_t cache_sample_rays(const CachePoint& cp, uint64_t index, const CacheOptions& o, CacheSampleRay* out) {
#if defined(IIF_CACHE_AVX2)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return avx2_lanes::sample_rays(cp, index, o, out);
#endif
  return cache_sample_rays_sse(cp, index, o, out);
}

}  // namespace iif::ipt
