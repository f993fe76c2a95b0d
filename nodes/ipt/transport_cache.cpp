#include "ipt/transport_cache.h"

#include <Imath/half.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#include <immintrin.h>  // AVX2 sampler, compiled for that target only and chosen at run time
#endif
#include <stdexcept>

#include "core/rng.h"
#include "render/brdf.h"

namespace iif::ipt {

float half_to_float(uint16_t h) { return imath_half_to_float(h); }
uint16_t float_to_half(float f) {
  // Clamp to the half range so that huge radiance saturates at 65504 instead of becoming inf.
  return imath_float_to_half(std::clamp(f, -65504.0f, 65504.0f));
}

uint64_t IncidentLight::trace(const Ray* rays, size_t n, Vec3f* out, Pcg32& rng) const {
  // The SLF-terminated rays: their probes (slot prefetched) and where their values go.
  thread_local std::vector<SurfaceLightField::Probe> probes;
  thread_local std::vector<uint32_t> idx;
  probes.clear();
  idx.clear();
  uint64_t extra = 0;
  const Mesh& mesh = rays_.mesh();
  const bool paths = path_.materials && path_.max_depth > 1;
  CacheHits16 hk;
  for (size_t base = 0; base < n; base += 16) {
    const size_t m = std::min<size_t>(16, n - base);
    fast_->intersect16(rays + base, m, hk);
    for (size_t k = 0; k < m; ++k) {
      const size_t i = base + k;
      const int32_t prim = hk.prim[k];
      if (prim < 0) {
        out[i] = Vec3f(0);
        continue;
      }
      const int e = em_.of_prim(uint32_t(prim));
      if (e >= 0) {
        out[i] = le_[size_t(e)];
        continue;
      }
      const Vec3f x = rays[i].origin + rays[i].dir * hk.t[k];
      if (paths) {
        const uint32_t p = uint32_t(prim);
        int32_t object = p < mesh.object_id.size() ? int32_t(mesh.object_id[p]) : -1;
        BrdfParams mat = path_.materials->at(x, p, object);
        if (!(mat.roughness > path_.slf_roughness)) {
          Hit h;
          h.valid = true;
          h.t = hk.t[k];
          h.prim = p;
          h.u = hk.u[k];
          h.v = hk.v[k];
          h.ng = rays_.triangle_normal(p);
          out[i] = continue_path(rays[i], h, mat, rng, extra);
          continue;
        }
      }
      probes.push_back(slf_.probe(x));
      idx.push_back(uint32_t(i));
    }
  }
  for (size_t k = 0; k < idx.size(); ++k) out[idx[k]] = slf_.value(probes[k]);
  return extra;
}

Vec3f IncidentLight::continue_path(Ray ray, Hit h, BrdfParams m, Pcg32& rng, uint64_t& extra) const {
  const Mesh& mesh = rays_.mesh();
  const float eps = rays_.scene_epsilon();
  Vec3f throughput(1), L(0);
  for (int depth = 1;; ++depth) {
    // h: a valid hit on a non-emitter with material m, at the depth-th hit of Li's path.
    const Vec3f x = rays_.hit_position(h);
    if (m.roughness > path_.slf_roughness || depth >= path_.max_depth) {
      L += throughput * slf_.lookup(x);
      break;
    }
    const Vec3f wo = -ray.dir;
    const Vec3f n = dot(h.ng, wo) >= 0 ? h.ng : -h.ng;
    BrdfSample bs;
    float u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
    if (!brdf_sample(m, n, wo, u1, u2, u3, bs)) break;
    throughput = throughput * bs.weight;
    if (!(max_component(throughput) > 0) || !is_finite(throughput)) break;
    ray = Ray{x + n * eps, bs.wi};
    h = rays_.intersect(ray);
    ++extra;
    if (!h.valid) break;
    int e = em_.of_prim(h.prim);
    if (e >= 0) {
      L += throughput * le_[size_t(e)];
      break;
    }
    int32_t object = h.prim < mesh.object_id.size() ? int32_t(mesh.object_id[h.prim]) : -1;
    m = path_.materials->at(rays_.hit_position(h), h.prim, object);
  }
  return L;
}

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
// and G1(n.v), the same for every sample of the level; shared by the scalar and SSE samplers.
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

#if defined(__SSE2__)
namespace {

// Four lanes of the scalar code above, operation for operation (same order, no FMA), so the
// values are bit-identical to cache_sample_rays_scalar (tested); only the random numbers are
// drawn scalar, in the same order.
struct V3 {
  __m128 x, y, z;
};
inline __m128 splat(float v) { return _mm_set1_ps(v); }
inline V3 to_world4(const Frame& f, __m128 lx, __m128 ly, __m128 lz) {
  // t * l.x + b * l.y + n * l.z, per component, left to right as Frame::to_world.
  return {_mm_add_ps(_mm_add_ps(_mm_mul_ps(splat(f.t.x), lx), _mm_mul_ps(splat(f.b.x), ly)), _mm_mul_ps(splat(f.n.x), lz)),
          _mm_add_ps(_mm_add_ps(_mm_mul_ps(splat(f.t.y), lx), _mm_mul_ps(splat(f.b.y), ly)), _mm_mul_ps(splat(f.n.y), lz)),
          _mm_add_ps(_mm_add_ps(_mm_mul_ps(splat(f.t.z), lx), _mm_mul_ps(splat(f.b.z), ly)), _mm_mul_ps(splat(f.n.z), lz))};
}
inline __m128 dot4(const Vec3f& a, const V3& b) {
  return _mm_add_ps(_mm_add_ps(_mm_mul_ps(splat(a.x), b.x), _mm_mul_ps(splat(a.y), b.y)), _mm_mul_ps(splat(a.z), b.z));
}
inline void cos_sin_2pi4(__m128 u, __m128& c, __m128& s) {
  __m128 t = _mm_add_ps(_mm_mul_ps(u, splat(4.0f)), splat(0.5f));
  __m128i q = _mm_cvttps_epi32(t);
  __m128 a = _mm_mul_ps(_mm_sub_ps(_mm_sub_ps(t, _mm_cvtepi32_ps(q)), splat(0.5f)), splat(1.57079632679f));
  __m128 a2 = _mm_mul_ps(a, a);
  __m128 sa = _mm_mul_ps(
      a, _mm_add_ps(splat(1.0f),
                    _mm_mul_ps(a2, _mm_add_ps(splat(-1.0f / 6),
                                              _mm_mul_ps(a2, _mm_add_ps(splat(1.0f / 120), _mm_mul_ps(a2, splat(-1.0f / 5040))))))));
  __m128 ca = _mm_add_ps(
      splat(1.0f),
      _mm_mul_ps(a2, _mm_add_ps(splat(-0.5f),
                                _mm_mul_ps(a2, _mm_add_ps(splat(1.0f / 24),
                                                          _mm_mul_ps(a2, _mm_add_ps(splat(-1.0f / 720),
                                                                                    _mm_mul_ps(a2, splat(1.0f / 40320)))))))));
  const __m128i one = _mm_set1_epi32(1), two = _mm_set1_epi32(2);
  __m128 odd = _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_and_si128(q, one), one));
  __m128 x = _mm_or_ps(_mm_and_ps(odd, sa), _mm_andnot_ps(odd, ca));
  __m128 y = _mm_or_ps(_mm_and_ps(odd, ca), _mm_andnot_ps(odd, sa));
  __m128i xs = _mm_slli_epi32(_mm_and_si128(_mm_add_epi32(q, one), two), 30);
  __m128i ys = _mm_slli_epi32(_mm_and_si128(q, two), 30);
  c = _mm_xor_ps(x, _mm_castsi128_ps(xs));
  s = _mm_xor_ps(y, _mm_castsi128_ps(ys));
}

}  // namespace

size_t cache_sample_rays_sse(const CachePoint& cp, uint64_t index, const CacheOptions& o, CacheSampleRay* out) {
  const int L = int(o.levels.size());
  Pcg32 rng(o.seed, index);
  const Frame frame(cp.normal);
  size_t n = 0;
  alignas(16) float u1[4], u2[4], dx[4], dy[4], dz[4], w0[4], w1[4];
  const __m128 zero = _mm_setzero_ps(), onev = splat(1.0f);
  for (int s = 0; s < o.diffuse_spp; s += 4) {
    const int m = std::min(4, o.diffuse_spp - s);
    for (int k = 0; k < 4; ++k) {
      u1[k] = k < m ? rng.uniform() : 0.5f;
      u2[k] = k < m ? rng.uniform() : 0.5f;
    }
    __m128 U1 = _mm_load_ps(u1), c, sn;
    cos_sin_2pi4(_mm_load_ps(u2), c, sn);
    __m128 r = _mm_sqrt_ps(U1);
    V3 d = to_world4(frame, _mm_mul_ps(r, c), _mm_mul_ps(r, sn), _mm_sqrt_ps(_mm_max_ps(zero, _mm_sub_ps(onev, U1))));
    _mm_store_ps(dx, d.x);
    _mm_store_ps(dy, d.y);
    _mm_store_ps(dz, d.z);
    for (int k = 0; k < m; ++k) out[n++] = CacheSampleRay{Vec3f(dx[k], dy[k], dz[k]), 1.0f, 0.0f, 0};
  }
  const float nv = dot(cp.normal, cp.wo);
  for (int l = 0; l < L; ++l) {
    if (!cp.specular && l != L - 1) continue;
    const auto [a2, k, g1v] = ggx_level_constants(o.levels[l], nv);
    const int spp = o.level_spp[l];
    if (nv <= 0) {  // nothing traced, but the stream advances as in the scalar code
      for (int s = 0; s < spp; ++s) rng.uniform(), rng.uniform();
      continue;
    }
    const __m128 A2m1 = splat(a2 - 1.0f), K = splat(k), OneMinusK = splat(1.0f - k), G1V = splat(g1v), NV = splat(nv);
    for (int s = 0; s < spp; s += 4) {
      const int m = std::min(4, spp - s);
      for (int q = 0; q < 4; ++q) {
        u1[q] = q < m ? rng.uniform() : 0.5f;
        u2[q] = q < m ? rng.uniform() : 0.5f;
      }
      __m128 U1 = _mm_load_ps(u1);
      __m128 cos2 = _mm_div_ps(_mm_sub_ps(onev, U1), _mm_add_ps(onev, _mm_mul_ps(A2m1, U1)));
      __m128 cos_t = _mm_sqrt_ps(_mm_max_ps(zero, cos2)), sin_t = _mm_sqrt_ps(_mm_max_ps(zero, _mm_sub_ps(onev, cos2)));
      __m128 c, sn;
      cos_sin_2pi4(_mm_load_ps(u2), c, sn);
      V3 h = to_world4(frame, _mm_mul_ps(sin_t, c), _mm_mul_ps(sin_t, sn), cos_t);
      __m128 vh = dot4(cp.wo, h);
      // wi = h * (2 vh) - wo
      __m128 two_vh = _mm_mul_ps(splat(2.0f), vh);
      V3 wi{_mm_sub_ps(_mm_mul_ps(h.x, two_vh), splat(cp.wo.x)), _mm_sub_ps(_mm_mul_ps(h.y, two_vh), splat(cp.wo.y)),
            _mm_sub_ps(_mm_mul_ps(h.z, two_vh), splat(cp.wo.z))};
      __m128 nl = dot4(cp.normal, wi), nh = dot4(cp.normal, h);
      int valid = _mm_movemask_ps(_mm_and_ps(_mm_and_ps(_mm_cmpgt_ps(vh, zero), _mm_cmpgt_ps(nl, zero)), _mm_cmpgt_ps(nh, zero)));
      valid &= (1 << m) - 1;
      if (!valid) continue;
      // w = nl * g1v * vh / ((nl * (1 - k) + k) * nv * nh)
      __m128 num = _mm_mul_ps(_mm_mul_ps(nl, G1V), vh);
      __m128 den = _mm_mul_ps(_mm_mul_ps(_mm_add_ps(_mm_mul_ps(nl, OneMinusK), K), NV), nh);
      __m128 w = _mm_div_ps(num, den);
      __m128 mm = _mm_sub_ps(onev, vh), mm2 = _mm_mul_ps(mm, mm);
      __m128 f = _mm_mul_ps(_mm_mul_ps(mm2, mm2), mm);
      _mm_store_ps(w0, _mm_mul_ps(w, _mm_sub_ps(onev, f)));
      _mm_store_ps(w1, _mm_mul_ps(w, f));
      _mm_store_ps(dx, wi.x);
      _mm_store_ps(dy, wi.y);
      _mm_store_ps(dz, wi.z);
      for (int q = 0; q < m; ++q)
        if (valid & (1 << q)) out[n++] = CacheSampleRay{Vec3f(dx[q], dy[q], dz[q]), w0[q], w1[q], 1 + l};
    }
  }
  return n;
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define IIF_CACHE_AVX2 1
// The SSE sampler, eight lanes at a time (AVX2, chosen at run time): the same operations in
// the same order (no FMA: target "avx2" does not enable it), so the same bits (tested).
namespace {
#define IIF_AVX2 __attribute__((target("avx2")))
struct V3x8 {
  __m256 x, y, z;
};
IIF_AVX2 inline __m256 splat8(float v) { return _mm256_set1_ps(v); }
IIF_AVX2 inline V3x8 to_world8(const Frame& f, __m256 lx, __m256 ly, __m256 lz) {
  return {_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(splat8(f.t.x), lx), _mm256_mul_ps(splat8(f.b.x), ly)), _mm256_mul_ps(splat8(f.n.x), lz)),
          _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(splat8(f.t.y), lx), _mm256_mul_ps(splat8(f.b.y), ly)), _mm256_mul_ps(splat8(f.n.y), lz)),
          _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(splat8(f.t.z), lx), _mm256_mul_ps(splat8(f.b.z), ly)), _mm256_mul_ps(splat8(f.n.z), lz))};
}
IIF_AVX2 inline __m256 dot8(const Vec3f& a, const V3x8& b) {
  return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(splat8(a.x), b.x), _mm256_mul_ps(splat8(a.y), b.y)), _mm256_mul_ps(splat8(a.z), b.z));
}
IIF_AVX2 inline void cos_sin_2pi8(__m256 u, __m256& c, __m256& s) {
  __m256 t = _mm256_add_ps(_mm256_mul_ps(u, splat8(4.0f)), splat8(0.5f));
  __m256i q = _mm256_cvttps_epi32(t);
  __m256 a = _mm256_mul_ps(_mm256_sub_ps(_mm256_sub_ps(t, _mm256_cvtepi32_ps(q)), splat8(0.5f)), splat8(1.57079632679f));
  __m256 a2 = _mm256_mul_ps(a, a);
  __m256 sa = _mm256_mul_ps(
      a, _mm256_add_ps(splat8(1.0f),
                       _mm256_mul_ps(a2, _mm256_add_ps(splat8(-1.0f / 6),
                                                       _mm256_mul_ps(a2, _mm256_add_ps(splat8(1.0f / 120),
                                                                                       _mm256_mul_ps(a2, splat8(-1.0f / 5040))))))));
  __m256 ca = _mm256_add_ps(
      splat8(1.0f),
      _mm256_mul_ps(a2, _mm256_add_ps(splat8(-0.5f),
                                      _mm256_mul_ps(a2, _mm256_add_ps(splat8(1.0f / 24),
                                                                      _mm256_mul_ps(a2, _mm256_add_ps(splat8(-1.0f / 720),
                                                                                                      _mm256_mul_ps(a2, splat8(1.0f / 40320)))))))));
  const __m256i one = _mm256_set1_epi32(1), two = _mm256_set1_epi32(2);
  __m256 odd = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(q, one), one));
  __m256 x = _mm256_blendv_ps(ca, sa, odd);
  __m256 y = _mm256_blendv_ps(sa, ca, odd);
  __m256i xs = _mm256_slli_epi32(_mm256_and_si256(_mm256_add_epi32(q, one), two), 30);
  __m256i ys = _mm256_slli_epi32(_mm256_and_si256(q, two), 30);
  c = _mm256_xor_ps(x, _mm256_castsi256_ps(xs));
  s = _mm256_xor_ps(y, _mm256_castsi256_ps(ys));
}

IIF_AVX2 size_t cache_sample_rays_avx2(const CachePoint& cp, uint64_t index, const CacheOptions& o, CacheSampleRay* out) {
  const int L = int(o.levels.size());
  Pcg32 rng(o.seed, index);
  const Frame frame(cp.normal);
  size_t n = 0;
  alignas(32) float u1[8], u2[8], dx[8], dy[8], dz[8], w0[8], w1[8];
  const __m256 zero = _mm256_setzero_ps(), onev = splat8(1.0f);
  for (int s = 0; s < o.diffuse_spp; s += 8) {
    const int m = std::min(8, o.diffuse_spp - s);
    for (int k = 0; k < 8; ++k) {
      u1[k] = k < m ? rng.uniform() : 0.5f;
      u2[k] = k < m ? rng.uniform() : 0.5f;
    }
    __m256 U1 = _mm256_load_ps(u1), c, sn;
    cos_sin_2pi8(_mm256_load_ps(u2), c, sn);
    __m256 r = _mm256_sqrt_ps(U1);
    V3x8 d = to_world8(frame, _mm256_mul_ps(r, c), _mm256_mul_ps(r, sn), _mm256_sqrt_ps(_mm256_max_ps(zero, _mm256_sub_ps(onev, U1))));
    _mm256_store_ps(dx, d.x);
    _mm256_store_ps(dy, d.y);
    _mm256_store_ps(dz, d.z);
    for (int k = 0; k < m; ++k) out[n++] = CacheSampleRay{Vec3f(dx[k], dy[k], dz[k]), 1.0f, 0.0f, 0};
  }
  const float nv = dot(cp.normal, cp.wo);
  for (int l = 0; l < L; ++l) {
    if (!cp.specular && l != L - 1) continue;
    const auto [a2, k, g1v] = ggx_level_constants(o.levels[l], nv);
    const int spp = o.level_spp[l];
    if (nv <= 0) {  // nothing traced, but the stream advances as in the scalar code
      for (int s = 0; s < spp; ++s) rng.uniform(), rng.uniform();
      continue;
    }
    const __m256 A2m1 = splat8(a2 - 1.0f), K = splat8(k), OneMinusK = splat8(1.0f - k), G1V = splat8(g1v), NV = splat8(nv);
    for (int s = 0; s < spp; s += 8) {
      const int m = std::min(8, spp - s);
      for (int q = 0; q < 8; ++q) {
        u1[q] = q < m ? rng.uniform() : 0.5f;
        u2[q] = q < m ? rng.uniform() : 0.5f;
      }
      __m256 U1 = _mm256_load_ps(u1);
      __m256 cos2 = _mm256_div_ps(_mm256_sub_ps(onev, U1), _mm256_add_ps(onev, _mm256_mul_ps(A2m1, U1)));
      __m256 cos_t = _mm256_sqrt_ps(_mm256_max_ps(zero, cos2)), sin_t = _mm256_sqrt_ps(_mm256_max_ps(zero, _mm256_sub_ps(onev, cos2)));
      __m256 c, sn;
      cos_sin_2pi8(_mm256_load_ps(u2), c, sn);
      V3x8 h = to_world8(frame, _mm256_mul_ps(sin_t, c), _mm256_mul_ps(sin_t, sn), cos_t);
      __m256 vh = dot8(cp.wo, h);
      __m256 two_vh = _mm256_mul_ps(splat8(2.0f), vh);
      V3x8 wi{_mm256_sub_ps(_mm256_mul_ps(h.x, two_vh), splat8(cp.wo.x)), _mm256_sub_ps(_mm256_mul_ps(h.y, two_vh), splat8(cp.wo.y)),
              _mm256_sub_ps(_mm256_mul_ps(h.z, two_vh), splat8(cp.wo.z))};
      __m256 nl = dot8(cp.normal, wi), nh = dot8(cp.normal, h);
      int valid = _mm256_movemask_ps(_mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(vh, zero, _CMP_GT_OQ), _mm256_cmp_ps(nl, zero, _CMP_GT_OQ)),
                                                   _mm256_cmp_ps(nh, zero, _CMP_GT_OQ)));
      valid &= (1 << m) - 1;
      if (!valid) continue;
      __m256 num = _mm256_mul_ps(_mm256_mul_ps(nl, G1V), vh);
      __m256 den = _mm256_mul_ps(_mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(nl, OneMinusK), K), NV), nh);
      __m256 w = _mm256_div_ps(num, den);
      __m256 mm = _mm256_sub_ps(onev, vh), mm2 = _mm256_mul_ps(mm, mm);
      __m256 f = _mm256_mul_ps(_mm256_mul_ps(mm2, mm2), mm);
      _mm256_store_ps(w0, _mm256_mul_ps(w, _mm256_sub_ps(onev, f)));
      _mm256_store_ps(w1, _mm256_mul_ps(w, f));
      _mm256_store_ps(dx, wi.x);
      _mm256_store_ps(dy, wi.y);
      _mm256_store_ps(dz, wi.z);
      for (int q = 0; q < m; ++q)
        if (valid & (1 << q)) out[n++] = CacheSampleRay{Vec3f(dx[q], dy[q], dz[q]), w0[q], w1[q], 1 + l};
    }
  }
  return n;
}
#undef IIF_AVX2
}  // namespace
#endif

size_t cache_sample_rays(const CachePoint& cp, uint64_t index, const CacheOptions& o, CacheSampleRay* out) {
#if defined(IIF_CACHE_AVX2)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return cache_sample_rays_avx2(cp, index, o, out);
#endif
  return cache_sample_rays_sse(cp, index, o, out);
}
#else
size_t cache_sample_rays_sse(const CachePoint& cp, uint64_t index, const CacheOptions& o, CacheSampleRay* out) {
  return cache_sample_rays_scalar(cp, index, o, out);
}
size_t cache_sample_rays(const CachePoint& cp, uint64_t index, const CacheOptions& o, CacheSampleRay* out) {
  return cache_sample_rays_scalar(cp, index, o, out);
}
#endif

uint64_t integrate_cache(const IncidentLight& li, const EmitterGeometry& em, const std::vector<Vec3f>& le,
                         const std::vector<CachePoint>& points, const CacheOptions& o, float eps,
                         std::vector<float>& out, uint64_t* path_rays) {
  const int L = int(o.levels.size());
  if (int(o.level_spp.size()) != L) throw std::invalid_argument("CacheOptions: one spp per roughness level expected");
  const int F = cache_floats(L);
  size_t max_rays = size_t(std::max(o.diffuse_spp, 0));
  for (int spp : o.level_spp) max_rays += size_t(std::max(spp, 0));
  out.assign(points.size() * F, 0.0f);
  std::vector<uint64_t> rays_per_point(points.size(), 0), extra_per_point(points.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
    FtzDazScope ftz;
    // Per-task scratch: one point's rays are generated, traced and shaded as one batch.
    std::vector<CacheSampleRay> samples(max_rays);
    std::vector<Ray> rays(max_rays);
    std::vector<Vec3f> Li(max_rays);
    std::vector<Vec3f> s0(static_cast<size_t>(L)), s1(static_cast<size_t>(L));
    for (size_t p = r.begin(); p < r.end(); ++p) {
      const CachePoint& cp = points[p];
      float* v = &out[p * F];
      int own = cp.prim >= 0 ? em.of_prim(uint32_t(cp.prim)) : -1;
      if (own >= 0) {
        const Vec3f& e = le[size_t(own)];
        v[F - 3] = e.x, v[F - 2] = e.y, v[F - 1] = e.z;
      }
      const size_t n = cache_sample_rays(cp, p, o, samples.data());
      const Vec3f origin = cp.position + cp.normal * eps;
      for (size_t i = 0; i < n; ++i) rays[i] = Ray{origin, samples[i].dir};
      Pcg32 path_rng(o.seed ^ 0x9e3779b97f4a7c15ull, p);  // the path continuation's own stream
      const uint64_t extra = li.trace(rays.data(), n, Li.data(), path_rng);
      // Accumulate in sample order (the same sums, in the same order, as one ray at a time).
      Vec3f d(0);
      std::fill(s0.begin(), s0.end(), Vec3f(0));
      std::fill(s1.begin(), s1.end(), Vec3f(0));
      for (size_t i = 0; i < n; ++i) {
        const CacheSampleRay& sr = samples[i];
        if (sr.slot == 0) {
          d += Li[i];
        } else {
          s0[size_t(sr.slot - 1)] += Li[i] * sr.w0;
          s1[size_t(sr.slot - 1)] += Li[i] * sr.w1;
        }
      }
      if (o.diffuse_spp > 0) d = d / float(o.diffuse_spp);
      v[0] = d.x, v[1] = d.y, v[2] = d.z;
      for (int l = 0; l < L; ++l) {
        if (!cp.specular && l != L - 1) continue;
        const int spp = o.level_spp[l];
        Vec3f a = s0[l], b = s1[l];
        if (spp > 0) {
          a = a / float(spp);
          b = b / float(spp);
        }
        for (int c = 0; c < 3; ++c) {
          v[3 + 3 * l + c] = a[c];
          v[3 + 3 * L + 3 * l + c] = b[c];
        }
      }
      if (!cp.specular)  // the skip: every level holds the roughness-1 values
        for (int l = 0; l < L - 1; ++l)
          for (int c = 0; c < 3; ++c) {
            v[3 + 3 * l + c] = v[3 + 3 * (L - 1) + c];
            v[3 + 3 * L + 3 * l + c] = v[3 + 3 * L + 3 * (L - 1) + c];
          }
      rays_per_point[p] = n + extra;
      extra_per_point[p] = extra;
    }
  });
  uint64_t total = 0, extra = 0;
  for (auto n : rays_per_point) total += n;
  for (auto n : extra_per_point) extra += n;
  if (path_rays) *path_rays = extra;
  return total;
}

void TransportCache::set(size_t i, const float* values) {
  const int F = floats_per_pixel();
  if (data.size() < (i + 1) * F) data.resize(pixels.size() * F);
  for (int k = 0; k < F; ++k) data[i * F + k] = float_to_half(values[k]);
}

Vec3f TransportCache::get(size_t i, int off) const {
  const uint16_t* p = &data[i * floats_per_pixel() + off];
  return {half_to_float(p[0]), half_to_float(p[1]), half_to_float(p[2])};
}

void TransportCache::serialize(Writer& w) const {
  w.vec(levels);
  w.pod<int32_t>(stride);
  w.vec(pixels);
  w.vec(object);
  w.vec(prim);
  w.vec(position);
  w.vec(cos_view);
  w.vec(sees_emitter);
  w.vec(object_specular);
  w.vec(data);
  w.pod(rays);
}

std::shared_ptr<const TransportCache> TransportCache::deserialize(Reader& r) {
  auto c = std::make_shared<TransportCache>();
  c->levels = r.vec<float>();
  c->stride = r.pod<int32_t>();
  c->pixels = r.vec<TrainingPixel>();
  c->object = r.vec<int32_t>();
  c->prim = r.vec<int32_t>();
  c->position = r.vec<Vec3f>();
  c->cos_view = r.vec<float>();
  c->sees_emitter = r.vec<uint8_t>();
  c->object_specular = r.vec<uint8_t>();
  c->data = r.vec<uint16_t>();
  c->rays = r.pod<uint64_t>();
  size_t n = c->pixels.size();
  if (c->object.size() != n || c->prim.size() != n || c->position.size() != n || c->cos_view.size() != n || c->sees_emitter.size() != n ||
      c->data.size() != n * size_t(c->floats_per_pixel()))
    throw FormatError("TransportCache: array sizes disagree");
  return c;
}

void denoise_cache(const std::vector<TrainingPixel>& pixels, int stride, const std::vector<CachePoint>& points,
                   const std::vector<int32_t>& object, const std::vector<Vec3f>& cam,
                   const std::vector<std::pair<int, int>>& view_size, int levels, int radius,
                   std::vector<float>& values) {
  const int F = cache_floats(levels);
  const int filtered = F - 3;  // everything but Le
  const size_t n = pixels.size();
  std::vector<float> out(values);
  // Pixels are view-major: find each view's range and index its grid.
  size_t begin = 0;
  while (begin < n) {
    size_t end = begin;
    uint32_t view = pixels[begin].view;
    while (end < n && pixels[end].view == view) ++end;
    const int width = view_size[view].first, height = view_size[view].second;
    std::vector<int32_t> grid(size_t(width) * height, -1);
    for (size_t i = begin; i < end; ++i) grid[size_t(pixels[i].y) * width + pixels[i].x] = int32_t(i);
    const Vec3f eye = cam[view];
    tbb::parallel_for(tbb::blocked_range<size_t>(begin, end, 256), [&](const tbb::blocked_range<size_t>& r) {
      std::vector<double> acc(filtered);
      for (size_t i = r.begin(); i < r.end(); ++i) {
        if (points[i].prim < 0) continue;
        std::fill(acc.begin(), acc.end(), 0.0);
        double wsum = 0;
        float di = length(points[i].position - eye);
        for (int dy = -radius; dy <= radius; ++dy)
          for (int dx = -radius; dx <= radius; ++dx) {
            int x = int(pixels[i].x) + dx * stride, y = int(pixels[i].y) + dy * stride;
            if (x < 0 || y < 0 || x >= width || y >= height) continue;
            int32_t j = grid[size_t(y) * width + x];
            if (j < 0 || object[size_t(j)] != object[i]) continue;
            float nn = dot(points[i].normal, points[size_t(j)].normal);
            if (nn <= 0) continue;
            float dj = length(points[size_t(j)].position - eye);
            float rel = std::abs(dj - di) / std::max(di, 1e-6f);
            double w = std::exp(-(dx * dx + dy * dy) / (2.0 * radius * radius) - (1 - nn) / 0.02 - rel / 0.02);
            wsum += w;
            for (int k = 0; k < filtered; ++k) acc[k] += w * values[size_t(j) * F + k];
          }
        if (wsum > 0)
          for (int k = 0; k < filtered; ++k) out[i * F + k] = float(acc[k] / wsum);
      }
    });
    begin = end;
  }
  values.swap(out);
}

}  // namespace iif::ipt
