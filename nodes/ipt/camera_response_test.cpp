#include "ipt/camera_response.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"

using namespace iif;
using namespace iif::ipt;

TEST(MonotoneCrf, IdentityAndEndpoints) {
  MonotoneCrf c(16);
  for (float x : {0.0f, 0.01f, 0.3f, 0.77f, 1.0f})
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(c.apply(ch, x), x, 1e-6f);
  EXPECT_EQ(c.apply(0, -1.0f), 0.0f);
  EXPECT_EQ(c.apply(0, 2.0f), 1.0f);
}

TEST(MonotoneCrf, GammaMatchesPowerCurveAndInverts) {
  MonotoneCrf c = MonotoneCrf::gamma(2.2f, 32);
  double max_err = 0;
  for (int i = 0; i <= 1000; ++i) {
    float x = float(i) / 1000;
    max_err = std::max(max_err, double(std::abs(c.apply(1, x) - std::pow(x, 1 / 2.2f))));
    EXPECT_NEAR(c.inverse(1, c.apply(1, x)), x, 2e-5f);
  }
  EXPECT_LT(max_err, 0.01);  // piecewise-linear on (k/32)^2 knots
  EXPECT_EQ(c.apply(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(c.apply(2, 1), 1.0f);
}

TEST(MonotoneCrf, StaysMonotoneForAnyParameters) {
  Pcg32 rng(3, 1);
  MonotoneCrf c(8);
  std::vector<double> u(24);
  for (auto& x : u) x = 20 * (rng.uniform() - 0.5);  // wild, including near-degenerate increments
  c.set_params(u);
  for (int ch = 0; ch < 3; ++ch) {
    float prev = -1;
    for (int i = 0; i <= 512; ++i) {
      float y = c.apply(ch, float(i) / 512);
      EXPECT_GE(y, prev);
      EXPECT_TRUE(std::isfinite(y));
      prev = y;
    }
    EXPECT_FLOAT_EQ(prev, 1.0f);
  }
}

TEST(MonotoneCrf, FromTableReproducesTable) {
  CrfTable t;
  for (int ch = 0; ch < 3; ++ch)
    for (int i = 0; i < 1024; ++i) t.curve[ch].push_back(std::pow(float(i) / 1023, 1.0f / (1.8f + 0.2f * ch)));
  MonotoneCrf c = MonotoneCrf::from_table(t, 32);
  for (int ch = 0; ch < 3; ++ch)
    for (float x : {0.05f, 0.2f, 0.5f, 0.9f}) EXPECT_NEAR(c.apply(ch, x), std::pow(x, 1.0f / (1.8f + 0.2f * ch)), 0.01f);
}

// dLoss/du through v = normalised cumulative softplus, against central differences.
TEST(MonotoneCrf, BackpropMatchesFiniteDifferences) {
  Pcg32 rng(7, 2);
  MonotoneCrf c(6);
  std::vector<double> u(18);
  for (auto& x : u) x = rng.uniform() * 2 - 1;
  c.set_params(u);
  std::vector<double> gv(3 * 7);
  for (auto& g : gv) g = rng.uniform() * 2 - 1;
  auto loss = [&](const std::vector<double>& uu) {
    MonotoneCrf d(6);
    d.set_params(uu);
    double s = 0;
    for (int ch = 0; ch < 3; ++ch)
      for (int k = 0; k <= 6; ++k) s += gv[ch * 7 + k] * d.value(ch, k);
    return s;
  };
  std::vector<double> gu(18, 0.0);
  c.backprop_values(gv, gu);
  for (size_t j = 0; j < u.size(); ++j) {
    auto up = u, dn = u;
    up[j] += 1e-6;
    dn[j] -= 1e-6;
    EXPECT_NEAR(gu[j], (loss(up) - loss(dn)) / 2e-6, 1e-6) << j;
  }
}
