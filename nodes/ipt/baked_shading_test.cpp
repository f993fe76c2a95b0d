#include "ipt/baked_shading.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ipt/emitter_tint.h"

namespace iif::ipt {
namespace {

// Objects lit by a warm and a cool light whose mix varies across each object (t in [0, 1]); the
// true albedo is a per-object colour with per-pixel texture; the fused albedo carries
// chroma(E_true)^bake and the fit sees D = E_true's chroma raised to `solved_power` (the solved
// emitters' colour pulled toward grey), at the true luminance.
FitData two_light_room(double bake, double solved_power, double mix_range, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  const Vec3f warm(1.6f, 1.0f, 0.5f), cool(0.6f, 1.0f, 1.5f);
  FitData d;
  d.objects = 5;
  for (size_t ob = 0; ob < d.objects; ++ob) {
    const Vec3f base(0.2f + 0.6f * u(rng), 0.2f + 0.6f * u(rng), 0.2f + 0.6f * u(rng));
    for (int i = 0; i < 400; ++i) {
      const float t = 0.5f + float(mix_range) * (u(rng) - 0.5f);
      const Vec3f E = (warm * (1 - t) + cool * t) * (0.5f + u(rng));
      const Vec3f a = base * Vec3f(0.9f + 0.2f * u(rng), 0.9f + 0.2f * u(rng), 0.9f + 0.2f * u(rng));
      const Vec3f c = clamped_chroma(E);
      Vec3f baked, solved;
      for (int k = 0; k < 3; ++k) {
        baked[k] = a[k] * float(std::pow(c[k], bake));
        solved[k] = luminance(E) * float(std::pow(c[k], solved_power));
      }
      d.object.push_back(int32_t(ob));
      d.albedo.push_back(baked);
      d.D.push_back(solved);
    }
  }
  return d;
}

TEST(BakedShading, FindsTheExponentThePriorsBaked) {
  const BakedShading b = estimate_baked_shading(two_light_room(0.7, 1.0, 1.0, 1), {});
  ASSERT_TRUE(b.determined) << b.why;
  EXPECT_NEAR(b.bake, 0.7, 0.05);
  EXPECT_EQ(b.objects, 5u);
  EXPECT_EQ(b.pixels, 2000u);
  EXPECT_LT(b.slope_error, 0.1);
  for (double s : b.object_slope) EXPECT_NEAR(s, 0.7, 0.15);
}

TEST(BakedShading, ReadsTheSolvedLightsColourPowerIntoTheSlope) {
  // Solved emitters with half the true chroma (in log): the slope doubles, and dividing by
  // chroma(D)^slope still removes exactly what follows the light.
  const BakedShading b = estimate_baked_shading(two_light_room(0.6, 0.5, 1.0, 2), {});
  ASSERT_TRUE(b.determined) << b.why;
  EXPECT_NEAR(b.slope, 1.2, 0.08);
}

TEST(BakedShading, FindsNoneWhereThePriorsBakedNone) {
  const BakedShading b = estimate_baked_shading(two_light_room(0.0, 1.0, 1.0, 3), {});
  ASSERT_TRUE(b.determined) << b.why;
  EXPECT_NEAR(b.slope, 0.0, 0.05);
  EXPECT_LT(b.bake, 0.05);
}

TEST(BakedShading, SaysSoWhereTheLightsColourDoesNotVaryInsideObjects) {
  const BakedShading b = estimate_baked_shading(two_light_room(0.7, 1.0, 0.02, 4), {});
  EXPECT_FALSE(b.determined);
  EXPECT_EQ(b.bake, 0.0);
  EXPECT_NE(b.why.find("hardly varies"), std::string::npos) << b.why;
}

TEST(BakedShading, TakesAFixedExponentAndStillReportsTheRegression) {
  BakedShadingOptions o;
  o.fixed = 0.5;
  const BakedShading flat = estimate_baked_shading(two_light_room(0.7, 1.0, 0.02, 4), o);
  EXPECT_TRUE(flat.determined);
  EXPECT_EQ(flat.bake, 0.5);
  EXPECT_NE(flat.why.find("hardly varies"), std::string::npos) << flat.why;  // what the regression saw
  const BakedShading varied = estimate_baked_shading(two_light_room(0.7, 1.0, 1.0, 1), o);
  EXPECT_EQ(varied.bake, 0.5);
  EXPECT_NEAR(varied.slope, 0.7, 0.05);
}

TEST(BakedShading, SaysSoWithFewerThanTwoObjects) {
  FitData d = two_light_room(0.7, 1.0, 1.0, 5);
  for (int32_t& ob : d.object) ob = 0;
  d.objects = 1;
  const BakedShading b = estimate_baked_shading(d, {});
  EXPECT_FALSE(b.determined);
  EXPECT_EQ(b.bake, 0.0);
}

TEST(BakedShading, SkipsBlackPixelsAndSmallObjects) {
  FitData d = two_light_room(0.7, 1.0, 1.0, 6);
  d.albedo[0] = Vec3f(0.0f);
  d.D[1] = Vec3f(0.0f);
  d.objects = 6;  // object 5: three pixels, below min_object_pixels
  for (int i = 0; i < 3; ++i) {
    d.object.push_back(5);
    d.albedo.push_back(Vec3f(0.5f, 0.1f, 0.9f));
    d.D.push_back(Vec3f(1.0f, 1.0f, float(i + 1)));
  }
  const BakedShading b = estimate_baked_shading(d, {});
  ASSERT_TRUE(b.determined) << b.why;
  EXPECT_EQ(b.pixels, 1998u);
  EXPECT_EQ(b.objects, 5u);
  EXPECT_TRUE(std::isnan(b.object_slope[5]));
  EXPECT_NEAR(b.bake, 0.7, 0.05);
}

TEST(BakedShading, DebakingWithTheEstimateRestoresTheAlbedosChroma) {
  // The round trip the parameter fit makes: divide by chroma(D)^bake, compare with the truth's
  // log chroma (the texture's own colour spread is ~0.1 in ln).
  const FitData baked = two_light_room(0.7, 0.5, 1.0, 7);
  const FitData truth = two_light_room(0.0, 0.5, 1.0, 7);
  const BakedShading b = estimate_baked_shading(baked, {});
  ASSERT_TRUE(b.determined) << b.why;
  const FitData debaked = with_emitter_tint(baked, Vec3f(1.0f), b.bake);
  double err_before = 0, err_after = 0;
  for (size_t i = 0; i < truth.size(); ++i)
    for (int k = 0; k < 3; k += 2) {
      const auto lc = [&](const Vec3f& a) { return std::log(a[k] / a.y); };
      err_before += std::pow(lc(baked.albedo[i]) - lc(truth.albedo[i]), 2);
      err_after += std::pow(lc(debaked.albedo[i]) - lc(truth.albedo[i]), 2);
    }
  EXPECT_LT(err_after, 0.01 * err_before);
}

}  // namespace
}  // namespace iif::ipt
