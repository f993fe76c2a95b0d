// MLP forward against a naive implementation and backward against finite differences.
#include "learn/mlp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "core/rng.h"

namespace iif {
namespace {

std::vector<double> naive_forward(const Mlp& m, const float* x) {
  const int in = m.in_dim(), H = Mlp::kHidden, O = Mlp::kOut;
  const float* w = m.params().data();
  std::vector<double> h1(H), h2(H), o(O);
  for (int j = 0; j < H; ++j) {
    double a = 0;
    for (int i = 0; i < in; ++i) a += double(x[i]) * w[m.w1_offset() + size_t(i) * H + j];
    h1[j] = std::max(a, 0.0);
  }
  for (int j = 0; j < H; ++j) {
    double a = 0;
    for (int i = 0; i < H; ++i) a += h1[i] * w[m.w2_offset() + size_t(i) * H + j];
    h2[j] = std::max(a, 0.0);
  }
  for (int j = 0; j < O; ++j) {
    double a = 0;
    for (int i = 0; i < H; ++i) a += h2[i] * w[m.w3_offset() + size_t(i) * O + j];
    o[j] = a;
  }
  return o;
}

TEST(Mlp, ForwardMatchesNaive) {
  Mlp m(12, 3);
  Pcg32 rng(1, 1);
  const int B = 5;
  std::vector<float> x(B * 12), h1(B * 64), h2(B * 64), o(B * 10);
  for (float& v : x) v = rng.uniform() - 0.3f;
  m.forward(x.data(), B, h1.data(), h2.data(), o.data());
  for (int b = 0; b < B; ++b) {
    auto ref = naive_forward(m, x.data() + b * 12);
    for (int j = 0; j < 10; ++j) EXPECT_NEAR(o[b * 10 + j], ref[j], 1e-5);
  }
}

// Layer 3 is summed exactly as the one-output-at-a-time loop it replaced: each product rounded
// to float, then added in hidden-unit order starting from +0 (bit for bit, the trained fields
// depend on it). Odd B covers the one-ray tail of the two-ray loop.
TEST(Mlp, OutputLayerIsTheInOrderSumOfRoundedProducts) {
  Mlp m(32, 7);
  Pcg32 rng(3, 9);
  const int B = 7;
  std::vector<float> x(B * 32), h1(B * 64), h2(B * 64), o(B * 10);
  for (float& v : x) v = (rng.uniform() - 0.3f) * 3.0f;
  m.forward(x.data(), B, h1.data(), h2.data(), o.data());
  const float* w3 = m.params().data() + m.w3_offset();
  for (int b = 0; b < B; ++b)
    for (int k = 0; k < 10; ++k) {
      float acc = 0.0f;
      for (int j = 0; j < 64; ++j) {
        volatile float prod = h2[b * 64 + j] * w3[j * 10 + k];
        acc = acc + prod;
      }
      EXPECT_EQ(std::memcmp(&acc, &o[b * 10 + k], sizeof(float)), 0) << b << " " << k << ": " << acc << " vs " << o[b * 10 + k];
    }
}

// The blocked backward against the ray-by-ray reference, bit for bit: weight gradients
// accumulated onto a non-zero gradient, input gradients, a block of more than 64 rays (two
// blocks, the second partial), an input width that is not a multiple of 4, and zero inputs /
// zero head gradients (the skipped terms).
TEST(Mlp, ForwardIsBitIdenticalToTheReference) {
  for (int in : {32, 13, 64}) {
    Mlp m(in, 8);
    Pcg32 rng(6, uint64_t(in));
    const int B = 9;
    std::vector<float> x(size_t(B) * in), h1a(B * 64), h2a(B * 64), oa(B * 10), h1b(B * 64), h2b(B * 64), ob(B * 10);
    for (float& v : x) v = rng.uniform() < 0.2f ? 0.0f : (rng.uniform() - 0.4f) * 2.0f;
    m.forward(x.data(), B, h1a.data(), h2a.data(), oa.data());
    m.forward_reference(x.data(), B, h1b.data(), h2b.data(), ob.data());
    EXPECT_EQ(std::memcmp(h1a.data(), h1b.data(), h1a.size() * sizeof(float)), 0) << "h1, in " << in;
    EXPECT_EQ(std::memcmp(h2a.data(), h2b.data(), h2a.size() * sizeof(float)), 0) << "h2, in " << in;
    EXPECT_EQ(std::memcmp(oa.data(), ob.data(), oa.size() * sizeof(float)), 0) << "out, in " << in;
  }
}

TEST(Mlp, BackwardIsBitIdenticalToTheReference) {
  for (int in : {32, 13}) {
    Mlp m(in, 5);
    Pcg32 rng(4, uint64_t(in));
    const int B = 100;
    std::vector<float> x(size_t(B) * in), h1(B * 64), h2(B * 64), o(B * 10), dout(B * 10);
    for (float& v : x) v = rng.uniform() < 0.2f ? 0.0f : (rng.uniform() - 0.4f) * 2.0f;
    for (float& v : dout) v = rng.uniform() < 0.1f ? 0.0f : rng.uniform() - 0.5f;
    m.forward(x.data(), B, h1.data(), h2.data(), o.data());
    std::vector<float> g1(m.num_params()), g2, dx1(size_t(B) * in), dx2(size_t(B) * in);
    for (float& v : g1) v = (rng.uniform() - 0.5f) * 1e-3f;
    g2 = g1;
    m.backward(x.data(), h1.data(), h2.data(), dout.data(), B, g1.data(), dx1.data());
    m.backward_reference(x.data(), h1.data(), h2.data(), dout.data(), B, g2.data(), dx2.data());
    EXPECT_EQ(std::memcmp(g1.data(), g2.data(), g1.size() * sizeof(float)), 0) << "in " << in;
    EXPECT_EQ(std::memcmp(dx1.data(), dx2.data(), dx1.size() * sizeof(float)), 0) << "in " << in;
    m.backward(x.data(), h1.data(), h2.data(), dout.data(), B, g1.data(), nullptr);
    m.backward_reference(x.data(), h1.data(), h2.data(), dout.data(), B, g2.data(), nullptr);
    EXPECT_EQ(std::memcmp(g1.data(), g2.data(), g1.size() * sizeof(float)), 0) << "in " << in << ", no dx";
  }
}

TEST(Mlp, BackwardMatchesFiniteDifferences) {
  Mlp m(8, 4);
  Pcg32 rng(2, 2);
  const int B = 3;
  std::vector<float> x(B * 8), h1(B * 64), h2(B * 64), o(B * 10), dout(B * 10);
  for (float& v : x) v = rng.uniform() - 0.3f;
  for (float& v : dout) v = rng.uniform() - 0.5f;
  auto loss = [&] {
    double v = 0;
    for (int b = 0; b < B; ++b) {
      auto r = naive_forward(m, x.data() + b * 8);
      for (int j = 0; j < 10; ++j) v += r[j] * dout[b * 10 + j];
    }
    return v;
  };
  m.forward(x.data(), B, h1.data(), h2.data(), o.data());
  std::vector<float> grad(m.num_params(), 0.0f), dx(B * 8);
  m.backward(x.data(), h1.data(), h2.data(), dout.data(), B, grad.data(), dx.data());
  const double h = 1e-3;
  for (size_t i = 0; i < m.num_params(); i += 7) {
    const float p0 = m.params()[i];
    m.params()[i] = float(p0 + h);
    const double lp = loss();
    m.params()[i] = float(p0 - h);
    const double lm = loss();
    m.params()[i] = p0;
    EXPECT_NEAR(grad[i], (lp - lm) / (2 * h), 2e-3 * (1 + std::fabs(grad[i]))) << "param " << i;
  }
  for (size_t i = 0; i < x.size(); ++i) {
    const float x0 = x[i];
    x[i] = float(x0 + h);
    const double lp = loss();
    x[i] = float(x0 - h);
    const double lm = loss();
    x[i] = x0;
    EXPECT_NEAR(dx[i], (lp - lm) / (2 * h), 2e-3 * (1 + std::fabs(dx[i]))) << "input " << i;
  }
}

}  // namespace
}  // namespace iif
