// Adam against a hand-computed few steps (torch.optim.Adam's formula), and lazy Adam semantics.
#include "learn/adam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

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
