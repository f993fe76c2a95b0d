#include "learn/adam.h"

#include <tbb/parallel_for.h>
#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include <cmath>
#include <cstring>

namespace iif {

namespace {
struct Coeffs {
  float b1, b2, omb1, omb2, step, inv_sqrt_bc2, eps;
};
Coeffs coeffs(float lr, int64_t t, const AdamConfig& c) {
  const double bc1 = 1.0 - std::pow(double(c.beta1), double(t));
  const double bc2 = 1.0 - std::pow(double(c.beta2), double(t));
  return {c.beta1, c.beta2, 1.0f - c.beta1, 1.0f - c.beta2, float(lr / bc1), float(1.0 / std::sqrt(bc2)), c.eps};
}
inline void update_one(float& p, float& g, float& m, float& v, const Coeffs& k) {
  m = k.b1 * m + k.omb1 * g;
  v = k.b2 * v + k.omb2 * g * g;
  p -= k.step * m / (std::sqrt(v) * k.inv_sqrt_bc2 + k.eps);
}
typedef float F4 __attribute__((vector_size(16)));
typedef int32_t I4 __attribute__((vector_size(16)));
inline F4 load4(const float* p) {
  F4 v;
  std::memcpy(&v, p, 16);
  return v;
}
inline void store4(float* p, const F4& v) { std::memcpy(p, &v, 16); }
inline F4 sqrt4(const F4& v) {
#if defined(__SSE__)
  return F4(_mm_sqrt_ps(__m128(v)));
#else
  F4 r;
  for (int j = 0; j < 4; ++j) r[j] = std::sqrt(v[j]);
  return r;
#endif
}
// update_one on 4 lanes: the same operations in the same order on SSE vectors (the baseline
// x86-64 ISA has no FMA, so nothing is contracted and every lane rounds exactly as the scalar
// code does; mul, add, div and sqrt are correctly rounded IEEE operations in both). std::sqrt
// in update_one also keeps GCC from vectorising the scalar loop (errno), hence these by hand.
inline void update4(const F4& P, const F4& G, const F4& M, const F4& V, F4& P1, F4& M1, F4& V1, const Coeffs& k) {
  M1 = k.b1 * M + k.omb1 * G;
  V1 = k.b2 * V + k.omb2 * G * G;
  P1 = P - k.step * M1 / (sqrt4(V1) * k.inv_sqrt_bc2 + k.eps);
}

void update_range(float* __restrict p, float* __restrict g, float* __restrict m, float* __restrict v, size_t n,
                  const Coeffs& k, bool zero_grad) {
  size_t i = 0;
  const F4 zero = {};
  for (; i + 4 <= n; i += 4) {
    F4 P1, M1, V1;
    update4(load4(p + i), load4(g + i), load4(m + i), load4(v + i), P1, M1, V1, k);
    store4(p + i, P1);
    store4(m + i, M1);
    store4(v + i, V1);
    if (zero_grad) store4(g + i, zero);
  }
  for (; i < n; ++i) {
    update_one(p[i], g[i], m[i], v[i], k);
    if (zero_grad) g[i] = 0.0f;
  }
}

// Lazy Adam on the lanes of 4 consecutive floats whose bit is set in `mask` (bit j = float j);
// lanes outside the mask are written back unchanged (the caller owns all four floats).
inline void update_masked4(float* p, float* g, float* m, float* v, unsigned mask, const Coeffs& k) {
  const F4 P = load4(p), G = load4(g), M = load4(m), V = load4(v);
  F4 P1, M1, V1;
  update4(P, G, M, V, P1, M1, V1, k);
  const I4 sel = {-int32_t(mask & 1), -int32_t((mask >> 1) & 1), -int32_t((mask >> 2) & 1), -int32_t((mask >> 3) & 1)};
  const F4 zero = {};
  store4(p, sel ? P1 : P);
  store4(g, sel ? zero : G);
  store4(m, sel ? M1 : M);
  store4(v, sel ? V1 : V);
}
}  // namespace

void adam_update(float* p, float* g, AdamState& s, size_t n, float lr, int64_t t, const AdamConfig& c,
                 bool zero_grad) {
  const Coeffs k = coeffs(lr, t, c);
  constexpr size_t kChunk = 1 << 16;
  if (n <= kChunk) {
    update_range(p, g, s.m.data(), s.v.data(), n, k, zero_grad);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<size_t>(0, (n + kChunk - 1) / kChunk), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t ch = r.begin(); ch < r.end(); ++ch) {
      const size_t b = ch * kChunk, e = std::min(n, b + kChunk);
      update_range(p + b, g + b, s.m.data() + b, s.v.data() + b, e - b, k, zero_grad);
    }
  });
}

void adam_update_reference(float* p, float* g, AdamState& s, size_t n, float lr, int64_t t, const AdamConfig& c,
                           bool zero_grad) {
  const Coeffs k = coeffs(lr, t, c);
  for (size_t i = 0; i < n; ++i) {
    update_one(p[i], g[i], s.m[i], s.v[i], k);
    if (zero_grad) g[i] = 0.0f;
  }
}

void adam_update_lazy_reference(float* p, float* g, AdamState& s, size_t n, uint64_t* touched, float lr, int64_t t,
                                const AdamConfig& c) {
  const Coeffs k = coeffs(lr, t, c);
  for (size_t w = 0; w < (n + 63) / 64; ++w) {
    uint64_t bits = touched[w];
    touched[w] = 0;
    while (bits) {
      const int b = __builtin_ctzll(bits);
      bits &= bits - 1;
      const size_t i = w * 64 + size_t(b);
      if (i >= n) break;
      update_one(p[i], g[i], s.m[i], s.v[i], k);
      g[i] = 0.0f;
    }
  }
}

void adam_update_lazy(float* p, float* g, AdamState& s, size_t n, uint64_t* touched, float lr, int64_t t,
                      const AdamConfig& c) {
  const Coeffs k = coeffs(lr, t, c);
  const size_t words = (n + 63) / 64;
  float* const m = s.m.data();
  float* const v = s.v.data();
  // The touched entries of a large table are scattered over ~70% of its 64-float words at the
  // demo's batch (docs/benchmarks.md): the loop waits on memory, not on arithmetic. Two things
  // cut that wait: 4-float groups instead of single floats (one vector load per array, half the
  // instructions, so more misses overlap) and prefetching the groups that will be touched a few
  // words ahead.
  constexpr size_t kAhead = 8;  // words (measured: 2 and 4 hide less, 16 no more)
  tbb::parallel_for(tbb::blocked_range<size_t>(0, words, 1024), [&](const tbb::blocked_range<size_t>& r) {
    const Coeffs kk = k;
    for (size_t w = r.begin(); w < r.end(); ++w) {
      uint64_t bits = touched[w];
      if (!bits) continue;
      touched[w] = 0;
      const size_t base = w * 64;
      if (w + kAhead < r.end()) {
        const uint64_t ahead = touched[w + kAhead];
        const size_t a = base + 64 * kAhead;
        for (int q = 0; q < 64; q += 16)  // one 64-byte line per array and 16 floats
          if ((ahead >> q) & 0xffff) {
            __builtin_prefetch(p + a + q, 1);
            __builtin_prefetch(g + a + q, 1);
            __builtin_prefetch(m + a + q, 1);
            __builtin_prefetch(v + a + q, 1);
          }
      }
      if (base + 64 > n) {  // the last, partial word: float by float
        for (; bits; bits &= bits - 1) {
          const size_t i = base + size_t(__builtin_ctzll(bits));
          if (i >= n) break;
          update_one(p[i], g[i], m[i], v[i], kk);
          g[i] = 0.0f;
        }
        continue;
      }
      while (bits) {
        const int b = __builtin_ctzll(bits) & ~3;
        const unsigned mask = unsigned(bits >> b) & 15u;
        bits &= ~(uint64_t(15) << b);
        const size_t i = base + size_t(b);
        update_masked4(p + i, g + i, m + i, v + i, mask, kk);
      }
    }
  });
}

}  // namespace iif
