#include "learn/adam.h"

#include <tbb/parallel_for.h>

#include <cmath>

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
void update_range(float* __restrict p, float* __restrict g, float* __restrict m, float* __restrict v, size_t n,
                  const Coeffs& k, bool zero_grad) {
  for (size_t i = 0; i < n; ++i) {
    update_one(p[i], g[i], m[i], v[i], k);
    if (zero_grad) g[i] = 0.0f;
  }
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

void adam_update_lazy(float* p, float* g, AdamState& s, size_t n, uint64_t* touched, float lr, int64_t t,
                      const AdamConfig& c) {
  const Coeffs k = coeffs(lr, t, c);
  const size_t words = (n + 63) / 64;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, words, 1024), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t w = r.begin(); w < r.end(); ++w) {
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
  });
}

}  // namespace iif
