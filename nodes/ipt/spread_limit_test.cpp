#include "ipt/spread_limit.h"

#include <gtest/gtest.h>

#include <cmath>

namespace iif::ipt {
namespace {

// Three objects of 100 pixels, roughness 0.2..0.8 and metallic 0.1..0.3 across each.
FitData three_objects() {
  FitData d;
  d.objects = 3;
  for (int ob = 0; ob < 3; ++ob)
    for (int i = 0; i < 100; ++i) {
      d.object.push_back(ob);
      d.albedo.push_back(Vec3f(0.5f));
      d.roughness.push_back(0.2f + 0.6f * float(i) / 99);
      d.metallic.push_back(0.1f + 0.2f * float(i) / 99);
    }
  return d;
}

CandidateSpread spread_of(float r, float m) {
  CandidateSpread s;
  s.roughness.assign(3, r);
  s.metallic.assign(3, m);
  s.known.assign(3, 1);
  return s;
}

constexpr float kFloor = PlausibilityOptions{}.spread_floor;  // the node's default

double* group(FitParams& p, size_t ob) { return &p.object[ob * kObjectParams]; }

TEST(SpreadLimit, MeanChangeIsTheTransformedMinusTheBaseOverAnObjectsPixels) {
  const FitData d = three_objects();
  FitParams p = FitParams::identity(3, MonotoneCrf(4));
  group(p, 1)[13] = 0.1;   // r + 0.1 (no clamp: r <= 0.8)
  group(p, 2)[12] = 0.5;   // 0.5 r: mean change -0.25 (r mean 0.5)
  group(p, 2)[15] = -0.2;  // m - 0.2 clamped at 0: m in [0.1, 0.3] -> mean change -0.15 (m 0.1..0.2 clamp)
  std::vector<double> dr, dm;
  mean_material_change(d, p, dr, dm);
  EXPECT_EQ(dr[0], 0.0);
  EXPECT_NEAR(dr[1], 0.1, 1e-6);
  EXPECT_NEAR(dr[2], -0.25, 1e-6);
  // Analytic: mean over m of max(m - 0.2, 0) - m = -0.2 + mean(max(0.2 - m, 0)); m uniform on
  // [0.1, 0.3]: mean(max(0.2 - m, 0)) = 0.5 * 0.05 = 0.025 -> -0.175.
  EXPECT_NEAR(dm[2], -0.175, 2e-3);
}

TEST(SpreadLimit, ShrinksAMoveBeyondTheSpreadToItAndLeavesTheRest) {
  FitData d = three_objects();
  FitParams p = FitParams::identity(3, MonotoneCrf(4));
  group(p, 0)[13] = 0.05;                      // within the spread 0.1: untouched
  group(p, 1)[12] = 0.5, group(p, 1)[13] = -0.1;  // 0.5 r - 0.1: mean change -0.35, r clamped at 0.02 low
  group(p, 2)[15] = 0.3;                       // metallic + 0.3 beyond the spread 0.1
  SpreadLimitOptions o;
  o.metallic = true;  // off by default
  SpreadLimited limited;
  const FitParams out = limit_to_candidate_spread(d, p, spread_of(0.1f, 0.1f), o, kFloor, &limited);
  EXPECT_EQ(limited.roughness_objects(), 1u);
  EXPECT_EQ(limited.metallic_objects(), 1u);
  for (int k = 0; k < kObjectParams; ++k) EXPECT_EQ(out.object[k], p.object[k]) << k;  // object 0 as it was
  std::vector<double> dr, dm;
  mean_material_change(d, out, dr, dm);
  EXPECT_NEAR(dr[1], -0.1, 1e-6);
  EXPECT_NEAR(dm[2], 0.1, 1e-6);
  // On the segment from identity to the fit: (1 + l (s - 1), l t) with one l.
  const double l = (1 - out.object[kObjectParams + 12]) / 0.5;
  EXPECT_NEAR(out.object[kObjectParams + 13], -0.1 * l, 1e-12);
  EXPECT_GT(l, 0.0);
  EXPECT_LT(l, 1.0);
  // The albedo part is not touched.
  for (int k = 0; k < 12; ++k) EXPECT_EQ(out.object[kObjectParams + k], p.object[kObjectParams + k]);
}

TEST(SpreadLimit, LeavesObjectsTheSpreadDoesNotKnowAndDiffuseOnes) {
  FitData d = three_objects();
  d.object_specular = {1, 0, 1};  // object 1: r, m frozen in the fit
  FitParams p = FitParams::identity(3, MonotoneCrf(4));
  for (size_t ob = 0; ob < 3; ++ob) group(p, ob)[13] = 0.3;
  CandidateSpread s = spread_of(0.1f, 0.1f);
  s.known[2] = 0;
  SpreadLimited limited;
  const FitParams out = limit_to_candidate_spread(d, p, s, {}, kFloor, &limited);
  EXPECT_EQ(limited.roughness_objects(), 1u);  // object 0 only
  EXPECT_EQ(out.object[kObjectParams + 13], 0.3);
  EXPECT_EQ(out.object[2 * kObjectParams + 13], 0.3);
  EXPECT_LT(out.object[13], 0.3);
}

TEST(SpreadLimit, TheFloorAndTheSwitches) {
  const FitData d = three_objects();
  FitParams p = FitParams::identity(3, MonotoneCrf(4));
  group(p, 0)[13] = 0.02;  // beyond a spread of 0 but under the floor 0.05
  group(p, 1)[15] = 0.2;
  SpreadLimitOptions o;
  EXPECT_FALSE(o.metallic);  // the default
  SpreadLimited limited;
  const FitParams out = limit_to_candidate_spread(d, p, spread_of(0.0f, 0.0f), o, /*spread_floor=*/0.05f, &limited);
  EXPECT_EQ(limited.roughness_objects(), 0u);
  EXPECT_EQ(limited.metallic_objects(), 0u);
  EXPECT_EQ(out.object, p.object);
}

TEST(SpreadLimit, ThePlausibilityWarningSaysWhatTheOutputHolds) {
  const FitData d = three_objects();
  FitParams p = FitParams::identity(3, MonotoneCrf(4));
  group(p, 1)[13] = 0.15;  // r + 0.15 <= 0.95: no clamp
  const CandidateSpread s = spread_of(0.1f, 0.1f);
  SpreadLimited limited;
  limit_to_candidate_spread(d, p, s, {}, kFloor, &limited);
  EXPECT_EQ(limited.roughness, (std::vector<uint8_t>{0, 1, 0}));
  const auto w = plausibility_warnings(d, p, &s, {"a", "floor", "c"}, nullptr, {}, &limited);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("object 1 (floor): the fit moves its mean roughness by 0.15"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("; limited to the candidates' spread"), std::string::npos) << w[0];
  const auto unlimited = plausibility_warnings(d, p, &s, {"a", "floor", "c"});
  ASSERT_EQ(unlimited.size(), 1u);
  EXPECT_EQ(unlimited[0].find("limited"), std::string::npos);
}

}  // namespace
}  // namespace iif::ipt
