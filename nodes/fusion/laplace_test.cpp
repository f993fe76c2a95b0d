// Laplace reference (METHOD §3) against hand-computed values, and the transform clamps (§2).
#include "fusion/laplace.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace iif {
namespace {

TEST(Laplace, SoftmaxUniformAtZeroAndSharpAtLowTemperature) {
  float z[4] = {0, 0, 0, 0}, w[4];
  softmax_weights(z, 1, 4, 1.0f, w);
  for (float v : w) EXPECT_FLOAT_EQ(v, 0.25f);
  float z2[3] = {1.0f, 2.0f, 0.5f};
  softmax_weights(z2, 1, 3, 1.0f, w);
  const double e0 = std::exp(1.0), e1 = std::exp(2.0), e2 = std::exp(0.5), s = e0 + e1 + e2;
  EXPECT_NEAR(w[0], e0 / s, 1e-6);
  EXPECT_NEAR(w[1], e1 / s, 1e-6);
  softmax_weights(z2, 1, 3, 1e-9f, w);  // floored at 1e-6: no overflow, one-hot
  EXPECT_FLOAT_EQ(w[1], 1.0f);
  EXPECT_FLOAT_EQ(w[0] + w[2], 0.0f);
}

TEST(Laplace, SoftmaxStrideAndNonFinite) {
  // logits laid out [K][3]; group 1 read with stride 3.
  float z[6] = {0, 5, 0, 0, std::numeric_limits<float>::quiet_NaN(), 0}, w[2];
  softmax_weights(z + 1, 3, 2, 1.0f, w);
  EXPECT_FLOAT_EQ(w[0], 1.0f);
  EXPECT_FLOAT_EQ(w[1], 0.0f);
  float bad[2] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN()};
  softmax_weights(bad, 1, 2, 1.0f, w);
  EXPECT_FLOAT_EQ(w[0], 0.5f);
}

TEST(Laplace, LowerMedian) {
  float odd[5] = {5, 1, 4, 2, 3};
  EXPECT_EQ(lower_median(odd, 5), 3.0f);
  float even[4] = {4, 1, 3, 2};  // middle values 2, 3: the lower one, as torch.median
  EXPECT_EQ(lower_median(even, 4), 2.0f);
  float one[1] = {7};
  EXPECT_EQ(lower_median(one, 1), 7.0f);
}

TEST(Laplace, ReferenceByHand) {
  // K = 4, uniform weights. Albedo R values 0.1 0.2 0.3 0.8: mu = 0.35, |x-mu| = .25 .15 .05 .45,
  // lower median = 0.15. Roughness all 0.5: b at the 0.01 floor. Metallic weights one-hot on k=3.
  const int K = 4;
  float x[K * 5] = {0.1f, 0.5f, 0.5f, 0.5f, 0.0f,  //
                    0.2f, 0.5f, 0.5f, 0.5f, 0.0f,  //
                    0.3f, 0.5f, 0.5f, 0.5f, 0.0f,  //
                    0.8f, 0.5f, 0.5f, 0.5f, 1.0f};
  float w[K * 3];
  for (int k = 0; k < K; ++k) w[k * 3] = w[k * 3 + 1] = 0.25f, w[k * 3 + 2] = (k == 3) ? 1.0f : 0.0f;
  float mu[5], b[5], scratch[K];
  laplace_reference(x, w, K, mu, b, scratch);
  EXPECT_NEAR(mu[0], 0.35f, 1e-6);
  EXPECT_NEAR(b[0], 0.15f, 1e-6);
  EXPECT_NEAR(mu[1], 0.5f, 1e-6);
  EXPECT_FLOAT_EQ(b[1], kLaplaceScaleFloor);
  EXPECT_NEAR(mu[3], 0.5f, 1e-6);
  EXPECT_FLOAT_EQ(b[3], kLaplaceScaleFloor);
  EXPECT_NEAR(mu[4], 1.0f, 1e-6);  // one-hot on the candidate at 1
  // deviations 1 1 1 0 -> lower median of {0,1,1,1} = 1
  EXPECT_NEAR(b[4], 1.0f, 1e-6);
}

TEST(Laplace, TransformsClamp) {
  const float T[12] = {2, 0, 0, 0, 0, 1, 0, -0.5f, 0, 0, 1, 0.25f};
  Vec3f o = apply_albedo_transform(T, {0.7f, 0.3f, 0.9f});
  EXPECT_FLOAT_EQ(o.x, 1.0f);  // 1.4 clamped
  EXPECT_FLOAT_EQ(o.y, 0.0f);  // -0.2 clamped
  EXPECT_FLOAT_EQ(o.z, 1.0f);  // 1.15 clamped
  const float r[2] = {1.0f, -0.5f};
  EXPECT_FLOAT_EQ(apply_roughness_transform(r, 0.3f), kBaseRoughnessMin);
  const float m[2] = {0.5f, 0.1f};
  EXPECT_FLOAT_EQ(apply_metallic_transform(m, 0.4f), 0.3f);
}

TEST(Laplace, ReferenceMapsUseSegmentsTransformsAndBackground) {
  // One 2x1 view, K = 2. Pixel 0 is segment 0, pixel 1 background.
  Candidates c;
  c.K = 2;
  c.views.resize(1);
  c.views[0].width = 2;
  c.views[0].height = 1;
  c.views[0].data = {51, 102, 153, 204, 0,  /*k0 p1*/ 9, 9, 9, 9, 9,
                     255, 255, 255, 255, 255, /*k1 p1*/ 9, 9, 9, 9, 9};
  Segments s;
  s.segments = {{0, 3, 1}};
  s.pixel_segment = {{0, -1}};
  Alignment a = Alignment::identity(1, 2);
  a.albedo_at(0, 1)[0] = 0.5f;  // candidate 1 red halved
  auto maps = laplace_reference_maps(c, s, a, 1.0f);
  ASSERT_EQ(maps.views.size(), 1u);
  const auto& m = maps.views[0];
  EXPECT_NEAR(m.albedo.at(0, 0, 0), 0.5f * (0.2f + 0.5f), 1e-6);
  EXPECT_NEAR(m.albedo.at(0, 0, 1), 0.5f * (0.4f + 1.0f), 1e-6);
  EXPECT_NEAR(m.albedo_scale.at(0, 0, 1), 0.3f, 1e-6);  // |x - mu| = 0.3 for both
  EXPECT_NEAR(m.roughness.at(0, 0), 0.5f * (0.8f + 1.0f), 1e-6);
  EXPECT_EQ(m.albedo.at(1, 0, 0), 0.0f);
  EXPECT_EQ(m.roughness_scale.at(1, 0), 0.0f);
  Alignment wrong = Alignment::identity(2, 2);
  EXPECT_THROW(laplace_reference_maps(c, s, wrong, 1.0f), std::invalid_argument);
}

}  // namespace
}  // namespace iif
