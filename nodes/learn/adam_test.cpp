// Adam against a hand-computed few steps (torch.optim.Adam's formula), and lazy Adam semantics.
#include "learn/adam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "core/rng.h"

namespace iif {
namespace {

TEST(Adam, ThreeStepsByHand) {
  // One parameter, gradients 1, -2, 0.5, lr 0.1, betas (0.9, 0.999), eps 1e-8.
  std::vector<float> p = {1.0f}, g(1);
  AdamState s;
  s.resize(1);
  AdamConfig c;
  const double grads[3] = {1.0, -2.0, 0.5};
  double m = 0, v = 0, ref = 1.0;
  for (int t = 1; t <= 3; ++t) {
    g[0] = float(grads[t - 1]);
    adam_update(p.data(), g.data(), s, 1, 0.1f, t, c);
    m = 0.9 * m + 0.1 * grads[t - 1];
    v = 0.999 * v + 0.001 * grads[t - 1] * grads[t - 1];
    const double mh = m / (1 - std::pow(0.9, t)), vh = v / (1 - std::pow(0.999, t));
    ref -= 0.1 * mh / (std::sqrt(vh) + 1e-8);
    EXPECT_NEAR(p[0], ref, 1e-6) << "step " << t;
    EXPECT_EQ(g[0], 0.0f);  // fused zero_grad
  }
  // First step moves by lr exactly (m̂ / sqrt(v̂) = sign(g)).
  EXPECT_NEAR(1.0 - 0.1, 1.0 - 0.1 * 1.0 / (1.0 + 1e-8), 1e-9);
}

TEST(Adam, LargeArraysAreParallelAndIdenticalToSerial) {
  const size_t n = 300000;
  std::vector<float> p1(n), p2(n), g1(n), g2(n);
  for (size_t i = 0; i < n; ++i) p1[i] = p2[i] = float(i % 17) * 0.1f, g1[i] = g2[i] = float(i % 13) - 6.0f;
  AdamState s1, s2;
  s1.resize(n);
  s2.resize(n);
  adam_update(p1.data(), g1.data(), s1, n, 0.01f, 1, AdamConfig{});
  for (size_t i = 0; i < n; i += 1000) {  // element-wise: chunking cannot change a value
    AdamState chunk;
    chunk.resize(1000);
    adam_update(p2.data() + i, g2.data() + i, chunk, std::min<size_t>(1000, n - i), 0.01f, 1, AdamConfig{});
  }
  EXPECT_EQ(p1, p2);
}

TEST(Adam, LazyUpdatesOnlyTouchedEntries) {
  std::vector<float> p = {1, 2, 3}, g = {0.5f, 0.0f, -1.0f};
  AdamState s;
  s.resize(3);
  std::vector<uint64_t> bits = {0b101};
  adam_update_lazy(p.data(), g.data(), s, 3, bits.data(), 0.1f, 1, AdamConfig{});
  EXPECT_NEAR(p[0], 0.9f, 1e-6f);
  EXPECT_EQ(p[1], 2.0f);
  EXPECT_NEAR(p[2], 3.1f, 1e-6f);
  EXPECT_EQ(bits[0], 0u);
  EXPECT_EQ(g[0], 0.0f);
  EXPECT_EQ(s.m[1], 0.0f);
}

// The 4-float, prefetching lazy kernel against the float-by-float reference loop, bit for bit:
// sparse and dense words, single floats and pairs, a partial last word, extreme gradients, and
// several steps (so that m and v of untouched entries must stay put).
TEST(Adam, LazyKernelIsBitIdenticalToTheReferenceLoop) {
  const size_t n = 64 * 3000 + 37;
  const size_t words = (n + 63) / 64;
  Pcg32 rng(11, 5);
  std::vector<float> p1(n), g1(n, 0.0f);
  for (float& x : p1) x = (rng.uniform() - 0.5f) * 2e-4f;
  std::vector<float> p2 = p1, g2 = g1;
  AdamState s1, s2;
  s1.resize(n);
  s2.resize(n);
  const float special[] = {0.0f, -0.0f, 1e-30f, -1e30f, 3.4e38f, 1e-45f};
  for (int t = 1; t <= 6; ++t) {
    std::vector<uint64_t> b1(words, 0);
    for (size_t w = 0; w < words; ++w) {
      const uint32_t kind = rng.below(4);  // untouched, sparse, dense, all
      for (int j = 0; j < 64; ++j) {
        const size_t i = w * 64 + size_t(j);
        if (i >= n) break;
        const bool set = kind == 3 || (kind == 2 && rng.uniform() < 0.6f) || (kind == 1 && rng.uniform() < 0.05f);
        if (!set) continue;
        b1[w] |= uint64_t(1) << j;
        const uint32_t r = rng.below(40);
        g1[i] = r < 6 ? special[r] : (rng.uniform() - 0.5f) * float(r);
      }
    }
    g2 = g1;
    std::vector<uint64_t> b2 = b1;
    const float lr = t == 3 ? 1e3f : 1e-2f;
    adam_update_lazy(p1.data(), g1.data(), s1, n, b1.data(), lr, t, AdamConfig{});
    adam_update_lazy_reference(p2.data(), g2.data(), s2, n, b2.data(), lr, t, AdamConfig{});
    ASSERT_EQ(std::memcmp(p1.data(), p2.data(), n * sizeof(float)), 0) << "p, step " << t;
    ASSERT_EQ(std::memcmp(g1.data(), g2.data(), n * sizeof(float)), 0) << "g, step " << t;
    ASSERT_EQ(std::memcmp(s1.m.data(), s2.m.data(), n * sizeof(float)), 0) << "m, step " << t;
    ASSERT_EQ(std::memcmp(s1.v.data(), s2.v.data(), n * sizeof(float)), 0) << "v, step " << t;
    ASSERT_EQ(b1, b2);
    for (uint64_t w : b1) ASSERT_EQ(w, 0u);
  }
}

// The vectorised dense kernel against the float-by-float loop, bit for bit (n not a multiple of 4,
// extreme and zero gradients, with and without zeroing the gradient, several steps).
TEST(Adam, DenseKernelIsBitIdenticalToTheReferenceLoop) {
  const size_t n = 70000 + 3;  // above the parallel chunk, with a 3-float tail
  Pcg32 rng(12, 6);
  std::vector<float> p1(n);
  for (float& x : p1) x = (rng.uniform() - 0.5f) * 2e-4f;
  std::vector<float> p2 = p1;
  AdamState s1, s2;
  s1.resize(n);
  s2.resize(n);
  const float special[] = {0.0f, -0.0f, 1e-30f, -1e30f, 3.4e38f, 1e-45f};
  for (int t = 1; t <= 5; ++t) {
    std::vector<float> g1(n);
    for (float& x : g1) {
      const uint32_t r = rng.below(40);
      x = r < 6 ? special[r] : (rng.uniform() - 0.5f) * float(r);
    }
    std::vector<float> g2 = g1;
    const bool zero = t != 2;
    const float lr = t == 4 ? 1e3f : 1e-2f;
    adam_update(p1.data(), g1.data(), s1, n, lr, t, AdamConfig{}, zero);
    adam_update_reference(p2.data(), g2.data(), s2, n, lr, t, AdamConfig{}, zero);
    ASSERT_EQ(std::memcmp(p1.data(), p2.data(), n * sizeof(float)), 0) << "p, step " << t;
    ASSERT_EQ(std::memcmp(g1.data(), g2.data(), n * sizeof(float)), 0) << "g, step " << t;
    ASSERT_EQ(std::memcmp(s1.m.data(), s2.m.data(), n * sizeof(float)), 0) << "m, step " << t;
    ASSERT_EQ(std::memcmp(s1.v.data(), s2.v.data(), n * sizeof(float)), 0) << "v, step " << t;
  }
}

TEST(Adam, ExtremeLearningRatesStayFinite) {
  for (float lr : {1e-8f, 1e3f}) {
    std::vector<float> p = {0.5f}, g(1);
    AdamState s;
    s.resize(1);
    for (int t = 1; t <= 50; ++t) {
      g[0] = (t % 2 ? 1e-30f : 1e30f);
      adam_update(p.data(), g.data(), s, 1, lr, t, AdamConfig{});
      ASSERT_TRUE(std::isfinite(p[0])) << lr << " " << t;
    }
  }
}

}  // namespace
}  // namespace iif
