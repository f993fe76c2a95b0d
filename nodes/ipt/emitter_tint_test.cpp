#include "ipt/emitter_tint.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ipt/parameter_fit_testdata.h"

using namespace iif;
using namespace iif::ipt;

namespace {

// testdata fit data with a share in [0.2, 0.9] per pixel of its light from the emitters (D_e,
// S0_e, S1_e). coloured: the emitters' share warm and the rest cool (D rewritten), so the
// irradiance's colour varies inside every object.
FitData with_emitter_share(uint64_t seed, bool coloured) {
  FitData d = testdata::make_fit_data(6000, 6, seed);
  Pcg32 rng(seed, 1);
  const size_t L = d.levels.size();
  const Vec3f warm(1.25f, 1.0f, 0.7f), cool(0.8f, 1.0f, 1.3f);
  for (size_t i = 0; i < d.size(); ++i) {
    const float share = 0.2f + 0.7f * rng.uniform();
    d.view.push_back(uint32_t(i % 24));
    if (coloured) {
      const float D = d.D[i].y;
      d.D_e.push_back(share * D * warm);
      d.D[i] = d.D_e[i] + (1 - share) * D * cool;
    } else {
      d.D_e.push_back(d.D[i] * share);
    }
    for (size_t l = 0; l < L; ++l) {
      d.S0_e.push_back(d.S0[i * L + l] * share);
      d.S1_e.push_back(d.S1[i * L + l] * share);
    }
  }
  return d;
}

// d's observations rendered (LDR, x^(1/2.2), identity transforms) under the emitters' part times
// true_gain; returns the data under that gain.
FitData observe_under_gain(FitData& d, const Vec3f& true_gain) {
  FitData truth = with_emitter_gain(d, true_gain);
  testdata::render_observations(truth, FitParams::identity(d.objects, MonotoneCrf::gamma(2.2f)), true);
  d.observed = truth.observed;
  return truth;
}

// Fit data whose light is part emitter (a share in [0.2, 0.9] per pixel), part SLF, with the
// observations rendered (LDR, x^(1/2.2), identity transforms) under the emitters' part times
// true_gain: the cache's emitters have the wrong colour unless true_gain is 1.
FitData tinted_data(const Vec3f& true_gain, uint64_t seed) {
  FitData d = with_emitter_share(seed, false);
  observe_under_gain(d, true_gain);
  return d;
}

// with_emitter_share's coloured light, observed under true_gain with the true albedo; the fit's
// base albedo is that albedo times the true irradiance's chroma^true_bake (a predictor that left
// that share of the light's colour in its albedo).
FitData baked_data(const Vec3f& true_gain, double true_bake, uint64_t seed) {
  FitData d = with_emitter_share(seed, true);
  const FitData truth = observe_under_gain(d, true_gain);
  for (size_t i = 0; i < d.size(); ++i) {
    const Vec3f c = clamped_chroma(truth.D[i]);
    for (int k = 0; k < 3; ++k) d.albedo[i][k] *= float(std::pow(double(c[k]), true_bake));
  }
  return d;
}

FitOptions search_fit() {
  FitOptions o;
  o.fit_crf = false;
  o.epochs = 2;
  o.steps_per_epoch = 60;
  o.batch = 4096;
  o.optimizer = "adam";
  o.learning_rate = 0.02;
  o.w_roughness = o.w_metallic = 0;  // at the true gain the identity is then exact: data loss 0
  return o;
}

}  // namespace

TEST(EmitterTint, GainHasUnitLuminanceAndTheRatiosAsked) {
  const Vec3f g = emitter_gain(0.3, -0.2);
  EXPECT_NEAR(luminance(g), 1.0f, 1e-6f);
  EXPECT_NEAR(std::log(g.x / g.y), 0.3f, 1e-5f);
  EXPECT_NEAR(std::log(g.z / g.y), -0.2f, 1e-5f);
  const Vec3f one = emitter_gain(0, 0);
  EXPECT_NEAR(one.x, 1.0f, 1e-6f);
  EXPECT_NEAR(one.z, 1.0f, 1e-6f);
}

TEST(EmitterTint, WithEmitterGainMovesOnlyTheEmittersPart) {
  FitData d = tinted_data(Vec3f(1), 3);
  const Vec3f g(1.5f, 1.0f, 0.25f);
  FitData m = with_emitter_gain(d, g);
  for (size_t i = 0; i < d.size(); i += 97)
    for (int c = 0; c < 3; ++c) {
      const float slf = d.D[i][c] - d.D_e[i][c];
      EXPECT_NEAR(m.D[i][c], slf + g[c] * d.D_e[i][c], 1e-6f);
      EXPECT_NEAR(m.S0[i * 6 + 2][c], d.S0[i * 6 + 2][c] + (g[c] - 1) * d.S0_e[i * 6 + 2][c], 1e-6f);
    }
  FitData bare = testdata::make_fit_data(10, 2, 1);
  EXPECT_THROW(with_emitter_gain(bare, g), std::invalid_argument);
}

// The emitters' light is too blue and not red enough in the cache: the search finds the gain the
// observations were rendered with, on the held-out views.
TEST(EmitterTint, FindsTheGainTheImagesWereRenderedWith) {
  const double true_r = 0.25, true_b = -0.3;
  FitData d = tinted_data(emitter_gain(true_r, true_b), 7);
  HoldoutOptions ho;
  const HoldoutSplit split = split_holdout(d, ho);
  ASSERT_FALSE(split.held_out.empty());
  const EmitterTint t =
      search_emitter_tint(d, split, FitParams::identity(d.objects, MonotoneCrf::gamma(2.2f)), search_fit(), {});
  ASSERT_TRUE(t.applied) << t.why;
  EXPECT_NEAR(std::log(t.gain.x / t.gain.y), true_r, 0.05);
  EXPECT_NEAR(std::log(t.gain.z / t.gain.y), true_b, 0.05);
  EXPECT_LT(t.loss_with, 0.5 * t.loss_without);
  EXPECT_GE(t.trials.size(), 5u);
}

// Right colour already: nothing lowers the held-out loss by the margin, the gain stays 1 and the
// result says why; without the emitters' part or held-out pixels there is nothing to search.
TEST(EmitterTint, KeepsTheSolvedColourWhenNothingIsBetter) {
  FitData d = tinted_data(Vec3f(1), 9);
  const HoldoutSplit split = split_holdout(d, HoldoutOptions{});
  const FitParams init = FitParams::identity(d.objects, MonotoneCrf::gamma(2.2f));
  const EmitterTint t = search_emitter_tint(d, split, init, search_fit(), {});
  EXPECT_FALSE(t.applied);
  EXPECT_NE(t.why.find("lowers the held-out loss"), std::string::npos) << t.why;
  EXPECT_EQ(t.gain.x, 1.0f);
  EXPECT_EQ(t.gain.z, 1.0f);

  FitData bare = d;
  bare.D_e.clear();
  EXPECT_FALSE(search_emitter_tint(bare, split, init, search_fit(), {}).applied);
  EXPECT_NE(search_emitter_tint(bare, split, init, search_fit(), {}).why.find("emitters' part"), std::string::npos);
  HoldoutSplit none = split;
  none.held_out.clear();
  EXPECT_NE(search_emitter_tint(d, none, init, search_fit(), {}).why.find("no held-out pixels"), std::string::npos);
}

TEST(EmitterTint, IrradianceChromaIsScaleFreeClampedAndNeutralOnBlack) {
  const Vec3f c = clamped_chroma(Vec3f(2.0f, 1.0f, 0.5f));
  EXPECT_NEAR(luminance(c), 1.0f, 1e-6f);
  const Vec3f c10 = clamped_chroma(Vec3f(20.0f, 10.0f, 5.0f));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], c10[k], 1e-6f);
  EXPECT_NEAR(c.x / c.y, 2.0f, 1e-5f);
  EXPECT_EQ(clamped_chroma(Vec3f(0.0f)).x, 1.0f);
  EXPECT_EQ(clamped_chroma(Vec3f(1.0f, 0.0f, 0.0f)).y, 0.2f);  // clamped like the simulator's
}

// object_debake is the geometric mean of chroma(D)^-bake over each object's pixels, and
// with_emitter_tint divides each pixel's albedo by its own chroma^bake.
TEST(EmitterTint, DebakeDividesEachPixelAndAveragesGeometricallyPerObject) {
  FitData d = baked_data(Vec3f(1), 0.0, 5);
  const double bake = 0.6;
  const FitData t = with_emitter_tint(d, Vec3f(1), bake);
  const std::vector<Vec3f> m = object_debake(t, bake);
  ASSERT_EQ(m.size(), d.objects);
  std::vector<Vec3f> log_sum(d.objects, Vec3f(0.0f));
  std::vector<int> n(d.objects, 0);
  for (size_t i = 0; i < d.size(); ++i) {
    const Vec3f c = clamped_chroma(d.D[i]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(t.albedo[i][k], d.albedo[i][k] * std::pow(c[k], -bake), 1e-5f);
      log_sum[d.object[i]][k] += std::log(c[k]);
    }
    ++n[d.object[i]];
  }
  for (size_t ob = 0; ob < d.objects; ++ob)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(m[ob][k], std::exp(-bake * log_sum[ob][k] / n[ob]), 1e-4f);
  for (const Vec3f& one : object_debake(t, 0.0)) EXPECT_EQ(one.x, 1.0f);
}

// A predictor that baked 0.7 of the light's colour into the albedo and emitters solved too blue:
// searched with the gain, the exponent and the gain come back and the held-out loss collapses;
// the gain alone (the shipped search) settles elsewhere and explains far less.
TEST(EmitterTint, FindsTheBakedShadingColourWithTheGain) {
  const double true_r = 0.2, true_b = -0.25, true_bake = 0.7;
  FitData d = baked_data(emitter_gain(true_r, true_b), true_bake, 11);
  const HoldoutSplit split = split_holdout(d, HoldoutOptions{});
  const FitParams init = FitParams::identity(d.objects, MonotoneCrf::gamma(2.2f));
  EmitterTintOptions o;
  o.max_bake = 1.5;
  o.rounds = 3;
  const EmitterTint t = search_emitter_tint(d, split, init, search_fit(), o);
  ASSERT_TRUE(t.applied) << t.why;
  EXPECT_NEAR(t.bake, true_bake, 0.1);
  EXPECT_NEAR(std::log(t.gain.x / t.gain.y), true_r, 0.07);
  EXPECT_NEAR(std::log(t.gain.z / t.gain.y), true_b, 0.07);
  const EmitterTint gain_only = search_emitter_tint(d, split, init, search_fit(), EmitterTintOptions{});
  EXPECT_EQ(gain_only.bake, 0.0);
  EXPECT_LT(t.loss_with, 0.5 * gain_only.loss_with);
}

// No baked colour in the albedo: the exponent stays near 0 and the gain is still found.
TEST(EmitterTint, FindsNoBakeWhereThePredictorLeftNone) {
  const double true_r = 0.2, true_b = -0.25;
  FitData d = baked_data(emitter_gain(true_r, true_b), 0.0, 13);
  const HoldoutSplit split = split_holdout(d, HoldoutOptions{});
  EmitterTintOptions o;
  o.max_bake = 1.5;
  o.rounds = 3;
  const EmitterTint t =
      search_emitter_tint(d, split, FitParams::identity(d.objects, MonotoneCrf::gamma(2.2f)), search_fit(), o);
  ASSERT_TRUE(t.applied) << t.why;
  EXPECT_LT(t.bake, 0.1);
  EXPECT_NEAR(std::log(t.gain.x / t.gain.y), true_r, 0.07);
  EXPECT_NEAR(std::log(t.gain.z / t.gain.y), true_b, 0.07);
}
