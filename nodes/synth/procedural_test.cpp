#include "synth/procedural.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace iif::synth {
namespace {

TEST(ValueNoise, RangeDeterminismAndContinuity) {
  for (int i = 0; i < 2000; ++i) {
    Vec3f p{0.37f * i, -0.11f * i, 0.05f * i};
    float n = value_noise(p, 7);
    EXPECT_GE(n, 0.0f);
    EXPECT_LE(n, 1.0f);
    EXPECT_EQ(n, value_noise(p, 7));
    // Lipschitz: the quintic fade has slope <= 15/8 per lattice unit and the corner values
    // differ by < 1, so a step of 1e-3 changes the value by < 3 * 1.875e-3.
    EXPECT_LT(std::fabs(value_noise(p + Vec3f(1e-3f, 0, 0), 7) - n), 6e-3f);
    float f = fbm(p, 4, 3);
    EXPECT_GE(f, 0.0f);
    EXPECT_LE(f, 1.0f);
  }
  // At integer lattice points value noise equals the cell hash exactly.
  EXPECT_FLOAT_EQ(value_noise({3, -2, 5}, 11), cell_hash(3, -2, 5, 11));
  EXPECT_NE(value_noise({0.5f, 0.5f, 0.5f}, 1), value_noise({0.5f, 0.5f, 0.5f}, 2));
}

PatternSpec spec(Pattern t) {
  PatternSpec s;
  s.type = t;
  s.color_a = {0.8f, 0.2f, 0.1f};
  s.color_b = {0.1f, 0.3f, 0.7f};
  s.color_c = {0.05f, 0.05f, 0.05f};
  s.scale = 0.2f;
  s.roughness = 0.3f;
  s.roughness_b = 0.9f;
  s.seed = 5;
  return s;
}

// Albedo standard deviation (mean over channels) on a 1 m x 1 m patch with normal n.
double patch_std(const PatternSpec& s, Vec3f n) {
  std::vector<Vec3f> v;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) {
      float a = i / 64.0f, b = j / 64.0f;
      Vec3f p = std::fabs(n.z) > 0.5f ? Vec3f(a, b, 0.3f) : (std::fabs(n.x) > 0.5f ? Vec3f(0.3f, a, b) : Vec3f(a, 0.3f, b));
      v.push_back(eval_pattern(s, p, n).albedo);
    }
  Vec3f mean(0.0f);
  for (auto& c : v) mean += c;
  mean = mean / float(v.size());
  double var = 0;
  for (auto& c : v) {
    Vec3f d = c - mean;
    var += dot(d, d) / 3.0;
  }
  return std::sqrt(var / v.size());
}

TEST(Patterns, EveryPatternIsInRangeAndPatternedOnEveryFace) {
  for (Pattern t : {Pattern::Tiles, Pattern::Stripes, Pattern::Planks, Pattern::Wood, Pattern::Print, Pattern::Checker,
                    Pattern::Marble}) {
    PatternSpec s = spec(t);
    for (Vec3f n : {Vec3f(0, 0, 1), Vec3f(1, 0, 0), Vec3f(0, -1, 0)}) {
      EXPECT_GT(patch_std(s, n), 0.03) << to_string(t) << " is nearly flat on a face with normal " << n.x << n.y << n.z;
    }
    for (int i = 0; i < 500; ++i) {
      PatternSample p = eval_pattern(s, {0.013f * i, 0.007f * i, 0.011f * i}, {0, 0, 1});
      for (int c = 0; c < 3; ++c) {
        EXPECT_GE(p.albedo[c], 0.02f);
        EXPECT_LE(p.albedo[c], 0.95f);
      }
      EXPECT_GE(p.roughness, 0.02f);
      EXPECT_LE(p.roughness, 1.0f);
    }
  }
}

TEST(Patterns, SolidIsNearlyConstant) {
  PatternSpec s = spec(Pattern::Solid);
  EXPECT_LT(patch_std(s, {0, 0, 1}), 0.05);
  PatternSample p = eval_pattern(s, {0.2f, 0.4f, 0.1f}, {0, 0, 1});
  EXPECT_NEAR(p.albedo.x, 0.8f, 0.8f * 0.09f);  // within the +-8% plaster variation
}

TEST(Patterns, TileGroutAndCheckerCellsAreExact) {
  PatternSpec s = spec(Pattern::Tiles);
  // A point just past a tile boundary (fraction < grout width 0.06) is grout: colour c, roughness_b.
  PatternSample g = eval_pattern(s, {0.2f * 3 + 0.002f, 0.2f * 5 + 0.1f, 0}, {0, 0, 1});
  EXPECT_FLOAT_EQ(g.albedo.x, 0.05f);
  EXPECT_FLOAT_EQ(g.roughness, 0.9f);
  PatternSample t = eval_pattern(s, {0.2f * 3 + 0.1f, 0.2f * 5 + 0.1f, 0}, {0, 0, 1});
  EXPECT_FLOAT_EQ(t.roughness, 0.3f);

  PatternSpec c = spec(Pattern::Checker);
  // Neighbouring cells alternate between colour a and colour b (times a jitter in [0.9, 1.1]).
  PatternSample a = eval_pattern(c, {0.1f, 0.1f, 0.1f}, {0, 0, 1});
  PatternSample b = eval_pattern(c, {0.3f, 0.1f, 0.1f}, {0, 0, 1});
  bool a_is_a = std::fabs(a.albedo.x / a.albedo.y - 0.8f / 0.2f) < 1e-3f;
  bool b_is_a = std::fabs(b.albedo.x / b.albedo.y - 0.8f / 0.2f) < 1e-3f;
  EXPECT_NE(a_is_a, b_is_a);
}

TEST(Patterns, OriginShiftsThePattern) {
  PatternSpec s = spec(Pattern::Print);
  PatternSpec t = s;
  t.origin = {0.375f, 0.25f, 0.0f};  // exactly representable: p + origin - origin == p
  int differ = 0;
  for (int i = 0; i < 200; ++i) {
    Vec3f p{float(i) / 512.0f, float(3 * i) / 1024.0f, 0};
    differ += eval_pattern(s, p, {0, 0, 1}).albedo != eval_pattern(t, p, {0, 0, 1}).albedo;
    EXPECT_EQ(eval_pattern(s, p, {0, 0, 1}).albedo, eval_pattern(t, p + t.origin, {0, 0, 1}).albedo);
  }
  EXPECT_GT(differ, 50);
}

}  // namespace
}  // namespace iif::synth
