#include "render/crf.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"

namespace iif {
namespace {

TEST(Crf, IdentityByDefault) {
  Crf c;
  for (float x : {0.0f, 0.1f, 0.5f, 0.77f, 1.0f}) {
    EXPECT_NEAR(c.apply(0, x), x, 1e-6f);
    EXPECT_NEAR(c.inverse(2, x), x, 1e-6f);
  }
  EXPECT_EQ(c.apply(1, -3.0f), 0.0f);  // clamped
  EXPECT_EQ(c.apply(1, 7.0f), 1.0f);
  EXPECT_EQ(c.apply(1, std::nanf("")), 0.0f);
}

TEST(Crf, GammaCurveAndItsInverse) {
  Crf c = Crf::gamma(2.2f);
  for (float x : {0.01f, 0.2f, 0.5f, 0.9f}) {
    // Linear interpolation of 1024 samples of x^(1/2.2): accurate away from the steep foot.
    EXPECT_NEAR(c.apply(0, x), std::pow(x, 1 / 2.2f), 2e-3f) << x;
  }
  Pcg32 rng(1, 1);
  for (int i = 0; i < 10000; ++i) {
    float x = rng.uniform();
    for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(c.inverse(ch, c.apply(ch, x)), x, 1e-5f) << x;
  }
  Vec3f v{0.1f, 0.4f, 0.8f};
  Vec3f back = c.inverse(c.apply(v));
  EXPECT_NEAR(back.y, 0.4f, 1e-5f);
  EXPECT_THROW(Crf::gamma(0.0f), std::invalid_argument);
}

TEST(Crf, MonotonicityIsEnforcedByRunningMax) {
  CrfTable t;
  for (auto& c : t.curve) c = {0.0f, 0.3f, 0.2f, 0.25f, 0.6f, 1.0f};  // dips at samples 2 and 3
  Crf crf(t);
  CrfTable m = crf.table();
  std::vector<float> expect{0.0f, 0.3f, 0.3f, 0.3f, 0.6f, 1.0f};
  EXPECT_EQ(m.curve[0], expect);
  EXPECT_EQ(m.curve[2], expect);
  float prev = -1;
  for (int i = 0; i <= 1000; ++i) {
    float y = crf.apply(1, i / 1000.0f);
    ASSERT_GE(y, prev);
    prev = y;
  }
}

TEST(Crf, FlatRegionsInvertConsistently) {
  CrfTable t;
  for (auto& c : t.curve) c = {0.0f, 0.0f, 0.5f, 0.5f, 0.5f, 1.0f, 1.0f};  // flat foot, middle and top
  Crf crf(t);
  const float n1 = 6.0f;
  // A level hit by a flat run maps to its left end; in between, interpolation.
  EXPECT_FLOAT_EQ(crf.inverse(0, 0.5f), 2 / n1);
  EXPECT_FLOAT_EQ(crf.inverse(0, 0.0f), 0.0f);
  EXPECT_FLOAT_EQ(crf.inverse(0, 1.0f), 5 / n1);
  EXPECT_FLOAT_EQ(crf.inverse(0, 0.25f), 1.5f / n1);
  EXPECT_FLOAT_EQ(crf.inverse(0, 0.75f), 4.5f / n1);
  for (int i = 0; i <= 1000; ++i) {
    float y = i / 1000.0f;
    float x = crf.inverse(1, y);
    ASSERT_TRUE(std::isfinite(x));
    ASSERT_NEAR(crf.apply(1, x), y, 1e-6f) << y;  // a right inverse wherever the level is reached
  }
  EXPECT_EQ(crf.inverse(0, -1.0f), 0.0f);
  EXPECT_FLOAT_EQ(crf.inverse(0, 2.0f), 5 / n1);
  EXPECT_EQ(crf.inverse(0, std::nanf("")), 0.0f);
}

TEST(Crf, RejectsBadTables) {
  CrfTable empty;
  EXPECT_THROW(Crf{empty}, std::invalid_argument);
  CrfTable ragged;
  ragged.curve[0] = {0, 1};
  ragged.curve[1] = {0, 0.5f, 1};
  ragged.curve[2] = {0, 1};
  EXPECT_THROW(Crf{ragged}, std::invalid_argument);
  CrfTable nan;
  for (auto& c : nan.curve) c = {0, std::nanf(""), 1};
  EXPECT_THROW(Crf{nan}, std::invalid_argument);
}

TEST(Crf, LdrSynthesisQuantisesTheClippedResponse) {
  Image hdr(3, 1, 3);
  hdr.data = {0.0f, 0.1f, 0.2f, 0.25f, 0.5f, 1.0f, 10.0f, -1.0f, std::nanf("")};
  Crf c = Crf::gamma(2.0f);
  Image ldr = synthesize_ldr(hdr, 2.0f, c);
  ASSERT_EQ(ldr.channels, 3);
  for (size_t i = 0; i < hdr.data.size(); ++i) {
    float v = hdr.data[i] * 2.0f;
    v = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
    float expect = std::round(255.0f * c.apply(int(i % 3), v)) / 255.0f;
    EXPECT_FLOAT_EQ(ldr.data[i], expect) << i;
    EXPECT_FLOAT_EQ(ldr.data[i] * 255.0f, std::round(ldr.data[i] * 255.0f));  // 8-bit levels
  }
  EXPECT_FLOAT_EQ(ldr.data[6], 1.0f);  // saturated
  EXPECT_FLOAT_EQ(ldr.data[7], 0.0f);
  EXPECT_NEAR(ldr.data[1], std::round(255 * std::sqrt(0.2f)) / 255, 1e-6f);
}

// The evaluation's crf_l2 (moved here from eval with the function); x^p tables from Crf::gamma(1 / p).
TEST(CrfL2, IdenticalIsZeroAndLengthsMayDiffer) {
  EXPECT_NEAR(crf_l2(Crf::gamma(1, 1024).table(), Crf::gamma(1, 2).table()), 0.0, 1e-12);
}

TEST(CrfL2, MatchesIntegralOfSquaredDifference) {
  // f = x, g = x^2: mean of (x - x^2)^2 on [0, 1] is 1/30; 1024 samples approximate it to ~1e-4.
  double v = crf_l2(Crf::gamma(1, 4096).table(), Crf::gamma(0.5f, 4096).table());
  EXPECT_NEAR(v, 1.0 / 30.0, 2e-4);
}

TEST(CrfL2, EmptyThrows) { EXPECT_THROW(crf_l2(CrfTable{}, Crf::gamma(1, 8).table()), std::invalid_argument); }

}  // namespace
}  // namespace iif
