#include "synth/priors.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/image_io.h"
#include "synth/calibration.h"
#include "synth/prior_hard.h"

namespace iif::synth {
namespace {

// A 48 x 32 view with three objects (left, middle, right thirds) carrying stripes of
// different albedo, a bottom band of background (-1), and a smooth shading field.
struct Fixture {
  int W = 48, H = 32;
  Image albedo{48, 32, 3}, rough{48, 32, 1}, metal{48, 32, 1}, shading{48, 32, 1};
  std::vector<int32_t> ids;
  Fixture() {
    ids.assign(size_t(W) * H, -1);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        size_t i = size_t(y) * W + x;
        int obj = y >= 28 ? -1 : x / 16;
        ids[i] = obj;
        float stripe = (x / 2 + y / 3) % 2 ? 1.0f : 0.6f;
        Vec3f base = obj == 0 ? Vec3f(0.5f, 0.3f, 0.2f) : (obj == 1 ? Vec3f(0.2f, 0.4f, 0.5f) : Vec3f(0.45f));
        set_rgb(albedo, x, y, obj < 0 ? Vec3f(0.0f) : base * stripe);
        rough.data[i] = obj == 2 ? 0.2f : 0.6f + 0.1f * stripe;
        metal.data[i] = obj == 2 ? 1.0f : 0.0f;
        shading.data[i] = 0.3f + 1.7f * float(x + y) / float(W + H);
      }
  }
  PriorViewInput input(int view = 0) const {
    PriorViewInput in;
    in.view_index = view;
    in.albedo = &albedo;
    in.roughness = &rough;
    in.metallic = &metal;
    in.shading = &shading;
    in.object_index = &ids;
    return in;
  }
};

PriorSimOptions only(void (*set)(PriorSimOptions&)) {
  PriorSimOptions o = PriorSimOptions::none();
  o.K = 8;
  set(o);
  return o;
}

TEST(Priors, AllEffectsOffGivesQuantisedGroundTruth) {
  Fixture f;
  PriorSimOptions o = PriorSimOptions::none();
  o.K = 4;
  auto c = simulate_priors(f.input(), o);
  ASSERT_EQ(c.size(), 4u);
  for (const auto& k : c) {
    ASSERT_EQ(k.albedo.channels, 3);
    ASSERT_EQ(k.roughness.channels, 1);
    for (size_t i = 0; i < f.albedo.data.size(); ++i) ASSERT_EQ(k.albedo.data[i], quantize8(f.albedo.data[i]));
    for (size_t i = 0; i < f.rough.data.size(); ++i) {
      ASSERT_EQ(k.roughness.data[i], quantize8(f.rough.data[i]));
      ASSERT_EQ(k.metallic.data[i], quantize8(f.metal.data[i]));
    }
  }
}

TEST(Priors, ScaleErrorIsUndoneByAPerObjectAffineFit) {
  Fixture f;
  PriorSimOptions o = only([](PriorSimOptions& p) {
    p.scale_sigma = 0.3f;
    p.channel_sigma = 0.1f;
    p.offset_sigma = 0.03f;
  });
  auto c = simulate_priors(f.input(), o);
  double raw_mean = 0;
  for (const auto& k : c) {
    Image a = to_float(k.albedo);
    raw_mean += psnr8(a, f.albedo) / double(c.size());
    // Patterns survive: after the fit, only 8-bit rounding (and rare clamping) remains.
    EXPECT_GT(psnr8(fit_affine_per_object(a, f.albedo, f.ids), f.albedo), 40.0);
  }
  EXPECT_LT(raw_mean, 30.0);  // and the raw candidates really are off
}

TEST(Priors, BakedShadingIsOnePowerOfTheShadingField) {
  Fixture f;
  PriorSimOptions o = only([](PriorSimOptions& p) { p.shading_max = 0.8f; });
  auto c = simulate_priors(f.input(), o);
  std::set<int> distinct;
  for (const auto& k : c) {
    // gamma = log(candidate / truth) / log(shading), the same at every pixel.
    std::vector<double> g;
    for (size_t i = 0; i < f.ids.size(); ++i) {
      float s = f.shading.data[i], a = f.albedo.data[3 * i];
      if (f.ids[i] < 0 || std::fabs(std::log(s)) < 0.5f || a < 0.2f) continue;
      float cand = k.albedo.data[3 * i] / 255.0f;
      if (cand >= 1.0f) continue;
      g.push_back(std::log(cand / a) / std::log(s));
    }
    ASSERT_GT(g.size(), 50u);
    double mean = 0;
    for (double v : g) mean += v / double(g.size());
    for (double v : g) EXPECT_NEAR(v, mean, 0.05);
    EXPECT_GE(mean, -0.02);
    EXPECT_LE(mean, 0.82);
    distinct.insert(int(std::lround(mean * 100)));
  }
  EXPECT_GT(distinct.size(), 4u);  // a random strength per sample
}

TEST(Priors, TintIsSmoothAndVaries) {
  Fixture f;
  PriorSimOptions o = only([](PriorSimOptions& p) { p.tint_sigma = 0.2f; });
  auto c = simulate_priors(f.input(), o);
  for (const auto& k : c) {
    // Ratio candidate / truth on channel 0, object pixels only.
    double lo = 1e9, hi = -1e9, max_step = 0;
    for (int y = 0; y < 28; ++y)
      for (int x = 0; x + 1 < 48; ++x) {
        size_t i = size_t(y) * 48 + x;
        if (f.albedo.data[3 * i] < 0.25f || f.albedo.data[3 * (i + 1)] < 0.25f) continue;  // keep rounding small
        double r0 = (k.albedo.data[3 * i] / 255.0) / f.albedo.data[3 * i];
        double r1 = (k.albedo.data[3 * (i + 1)] / 255.0) / f.albedo.data[3 * (i + 1)];
        lo = std::min(lo, r0);
        hi = std::max(hi, r0);
        max_step = std::max(max_step, std::fabs(r1 - r0));
      }
    EXPECT_GT(hi - lo, 0.05);            // the tint changes across the image ...
    EXPECT_LT(max_step, 0.08 * (hi - lo) + 0.03);  // ... slowly (steps are quantisation sized)
  }
}

TEST(Priors, PixelNoiseHasTheRequestedStd) {
  Fixture f;
  PriorSimOptions o = only([](PriorSimOptions& p) { p.noise_sigma = 0.03f; });
  auto c = simulate_priors(f.input(), o);
  double sum = 0, sum2 = 0;
  size_t n = 0;
  for (const auto& k : c)
    for (size_t i = 0; i < f.albedo.data.size(); ++i) {
      if (f.ids[i / 3] < 0) continue;
      double d = k.albedo.data[i] / 255.0 - f.albedo.data[i];
      sum += d;
      sum2 += d * d;
      ++n;
    }
  double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.003);
  EXPECT_NEAR(sd, std::sqrt(0.03 * 0.03 + 1.0 / (12 * 255.0 * 255.0)), 0.003);
}

TEST(Priors, OutliersAreFlatMeanOrHueRotated) {
  Fixture f;
  PriorSimOptions o = only([](PriorSimOptions& p) { p.outlier_prob = 1.0f; });
  o.K = 16;
  auto c = simulate_priors(f.input(), o);
  int constant = 0, mean_colour = 0, hue = 0;
  for (const auto& k : c)
    for (int obj = 0; obj < 3; ++obj) {
      std::set<std::array<uint8_t, 3>> colours;
      Vec3f mean(0.0f);
      int n = 0;
      bool norm_kept = true;
      for (size_t i = 0; i < f.ids.size(); ++i) {
        if (f.ids[i] != obj) continue;
        colours.insert({k.albedo.data[3 * i], k.albedo.data[3 * i + 1], k.albedo.data[3 * i + 2]});
        Vec3f gt = rgb_at(f.albedo, int(i % 48), int(i / 48));
        mean += gt;
        ++n;
        Vec3f got(k.albedo.data[3 * i] / 255.0f, k.albedo.data[3 * i + 1] / 255.0f, k.albedo.data[3 * i + 2] / 255.0f);
        norm_kept &= std::fabs(length(got) - length(gt)) < 0.01f;
      }
      mean = mean / float(n);
      if (colours.size() == 1) {
        auto col = *colours.begin();
        bool is_mean = std::abs(col[0] - quantize8(mean.x)) <= 1 && std::abs(col[1] - quantize8(mean.y)) <= 1;
        (is_mean ? mean_colour : constant) += 1;
      } else {
        EXPECT_TRUE(norm_kept) << "a patterned outlier must be a pure hue rotation";
        hue += 1;
      }
    }
  EXPECT_GT(constant, 0);
  EXPECT_GT(mean_colour, 0);
  EXPECT_GT(hue, 0);
  EXPECT_EQ(constant + mean_colour + hue, 16 * 3);
}

TEST(Priors, RoughnessAndMetallicGetPerObjectBias) {
  Fixture f;
  PriorSimOptions o = only([](PriorSimOptions& p) {
    p.rough_bias_sigma = 0.1f;
    p.metal_bias_sigma = 0.1f;
  });
  auto c = simulate_priors(f.input(), o);
  for (const auto& k : c)
    for (int obj = 0; obj < 2; ++obj) {  // objects whose values are not clamped by the bias
      std::vector<double> dr;
      for (size_t i = 0; i < f.ids.size(); ++i)
        if (f.ids[i] == obj) dr.push_back(k.roughness.data[i] / 255.0 - f.rough.data[i]);
      double lo = *std::min_element(dr.begin(), dr.end()), hi = *std::max_element(dr.begin(), dr.end());
      if (lo > -0.55 && hi < 0.25) {
        EXPECT_LT(hi - lo, 2.5 / 255.0);  // one bias per object
      }
    }
}

TEST(Priors, DeterministicAndSeeded) {
  Fixture f;
  PriorSimOptions o;
  o.K = 3;
  auto a = simulate_priors(f.input(), o), b = simulate_priors(f.input(), o);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a[k].albedo.data, b[k].albedo.data);
  EXPECT_NE(a[0].albedo.data, a[1].albedo.data);
  auto other_view = simulate_priors(f.input(1), o);
  EXPECT_NE(a[0].albedo.data, other_view[0].albedo.data);
  o.seed = 9;
  auto c = simulate_priors(f.input(), o);
  EXPECT_NE(a[0].albedo.data, c[0].albedo.data);
}

TEST(Priors, DefaultsAreHardButRecoverable) {
  Fixture f;
  PriorSimOptions o;
  auto c = simulate_priors(f.input(), o);
  double raw = 0, fitted = 0;
  for (const auto& k : c) {
    Image a = to_float(k.albedo);
    raw += psnr8(a, f.albedo) / double(c.size());
    fitted += psnr8(fit_affine_per_object(a, f.albedo, f.ids), f.albedo) / double(c.size());
  }
  EXPECT_LT(raw, 20.0);
  EXPECT_GT(fitted, raw + 5.0);
}

TEST(Calibration, AffineFitIsExactForAnAffineMap) {
  Fixture f;
  Image p = f.albedo;
  for (size_t i = 0; i < f.ids.size(); ++i) {
    if (f.ids[i] < 0) continue;
    Vec3f a = rgb_at(f.albedo, int(i % 48), int(i / 48));
    // A mixing matrix with offset, invertible on the data.
    Vec3f q{0.5f * a.x + 0.1f * a.y + 0.05f, 0.7f * a.y + 0.02f, 0.2f * a.x + 0.6f * a.z + 0.1f};
    set_rgb(p, int(i % 48), int(i / 48), q);
  }
  EXPECT_LT(psnr8(p, f.albedo), 25.0);
  EXPECT_GT(psnr8(fit_affine_per_object(p, f.albedo, f.ids), f.albedo), 45.0);
  EXPECT_NEAR(psnr8(f.albedo, f.albedo), 100.0, 1e-9);
  Image q = f.albedo;
  q.data[0] += 0.1f;  // one value off by 0.1
  double d = (quantize8(q.data[0]) - quantize8(f.albedo.data[0])) / 255.0;
  EXPECT_NEAR(mse8(q, f.albedo), d * d / double(q.data.size()), 1e-3 * d * d / double(q.data.size()) + 1e-9);
}

TEST(Priors, ShadingFromHdrIsMedianNormalised) {
  Image hdr(4, 1, 3), alb(4, 1, 3);
  const float lum[4] = {0.1f, 0.2f, 0.4f, 100.0f};
  for (int x = 0; x < 4; ++x) {
    set_rgb(alb, x, 0, Vec3f(0.5f));
    set_rgb(hdr, x, 0, Vec3f(lum[x]));
  }
  std::vector<uint8_t> exclude{0, 0, 0, 1};
  Image s = shading_from_hdr(hdr, alb, &exclude);
  EXPECT_NEAR(s.data[0], 0.5f, 1e-5f);  // median of {0.2, 0.4, 0.8} is 0.4
  EXPECT_NEAR(s.data[1], 1.0f, 1e-5f);
  EXPECT_NEAR(s.data[2], 2.0f, 1e-5f);
  EXPECT_EQ(s.data[3], 1.0f);  // excluded
}

}  // namespace
}  // namespace iif::synth

namespace iif::synth {
namespace {

TEST(Priors, ShadingSmoothingStaysInsideObjects) {
  // Two objects (left / right half) with shading 0.5 and 2 plus +-0.2 checkerboard "render
  // noise": the object-aware filter removes most of the noise and never mixes the halves.
  const int W = 20, H = 10;
  Image hdr(W, H, 3), alb(W, H, 3, 0.5f);
  std::vector<int32_t> ids(size_t(W) * H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      ids[size_t(y) * W + x] = x < W / 2 ? 0 : 1;
      float base = x < W / 2 ? 0.5f : 2.0f, noise = ((x + y) % 2 ? 0.2f : -0.2f) * base;
      set_rgb(hdr, x, y, Vec3f((base + noise) * 0.5f));
    }
  Image raw = shading_from_hdr(hdr, alb);
  Image smooth = shading_from_hdr(hdr, alb, nullptr, &ids, 2);
  double raw_dev = 0, smooth_dev = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      // Deviation of each pixel from its own half's mean.
      size_t i = size_t(y) * W + x;
      double mean_raw = 0, mean_smooth = 0;
      int n = 0;
      for (size_t j = 0; j < ids.size(); ++j)
        if (ids[j] == ids[i]) {
          mean_raw += raw.data[j];
          mean_smooth += smooth.data[j];
          ++n;
        }
      mean_raw /= n;
      mean_smooth /= n;
      raw_dev += std::fabs(raw.data[i] - mean_raw) / mean_raw;
      smooth_dev += std::fabs(smooth.data[i] - mean_smooth) / mean_smooth;
      if (x == W / 2 - 1) {
        EXPECT_LT(smooth.data[i], smooth.data[i + 1] / 2);  // no bleeding across the edge
      }
    }
  EXPECT_NEAR(raw_dev / (W * H), 0.2, 0.01);
  EXPECT_LT(smooth_dev / (W * H), 0.05);
}


// --- view-level errors (7a-e): shared by the samples of a view, different between views ------

bool same_bytes(const ImageU8& a, const ImageU8& b) { return a.data == b.data; }

// Every view-level effect on its own: deterministic, identical for all K samples of a view
// (view_sample_jitter = 0), different in another view, and nothing when its parameter is 0.
TEST(ViewPriors, EachEffectIsDeterministicSharedAcrossSamplesAndDiffersAcrossViews) {
  Fixture f;
  // A bright spot on the glossy object 2 (roughness 0.2), so the highlight bake has work to do.
  for (int y = 4; y < 12; ++y)
    for (int x = 36; x < 44; ++x) f.shading.data[size_t(y) * f.W + x] *= 3.0f;
  struct Case {
    const char* name;
    void (*set)(PriorSimOptions&, float);
  };
  const Case cases[] = {
      {"view_scale", [](PriorSimOptions& p, float s) { p.view_scale_sigma = 0.4f * s; }},
      {"view_channel", [](PriorSimOptions& p, float s) { p.view_channel_sigma = 0.1f * s; }},
      {"view_shading", [](PriorSimOptions& p, float s) { p.view_shading_max = 0.8f * s; }},
      {"highlight", [](PriorSimOptions& p, float s) { p.highlight_bake = 1.0f * s; }},
      {"detail", [](PriorSimOptions& p, float s) { p.detail_sigma = 0.1f * s; }},
      {"warp", [](PriorSimOptions& p, float s) { p.warp_px = 1.0f * s; }},
      {"view_tint", [](PriorSimOptions& p, float s) { p.view_tint_sigma = 0.2f * s; }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    PriorSimOptions o = PriorSimOptions::none();
    o.K = 4;
    c.set(o, 1.0f);
    auto v0 = simulate_priors(f.input(0), o), again = simulate_priors(f.input(0), o);
    // View 1 sees the spot elsewhere (highlights follow the view's image; the seeded effects
    // differ by the view index alone).
    Fixture g = f;
    std::rotate(g.shading.data.begin(), g.shading.data.begin() + 5 * g.W, g.shading.data.end());
    auto v1 = simulate_priors(g.input(1), o);
    bool differs_from_truth = false;
    for (size_t i = 0; i < f.albedo.data.size(); ++i) differs_from_truth |= v0[0].albedo.data[i] != quantize8(f.albedo.data[i]);
    EXPECT_TRUE(differs_from_truth);
    for (int k = 0; k < o.K; ++k) {
      EXPECT_TRUE(same_bytes(v0[size_t(k)].albedo, again[size_t(k)].albedo));  // deterministic
      EXPECT_TRUE(same_bytes(v0[size_t(k)].albedo, v0[0].albedo));              // shared by the samples
    }
    EXPECT_FALSE(same_bytes(v0[0].albedo, v1[0].albedo));  // another view errs differently
    // Parameter 0 (the others left at their defaults): the quantised ground truth.
    PriorSimOptions off = PriorSimOptions::none();
    c.set(off, 0.0f);
    auto z = simulate_priors(f.input(0), off);
    for (size_t i = 0; i < f.albedo.data.size(); ++i) ASSERT_EQ(z[0].albedo.data[i], quantize8(f.albedo.data[i]));
  }
}

TEST(ViewPriors, SampleJitterPerturbsEachSampleAroundTheSharedViewError) {
  Fixture f;
  PriorSimOptions o = PriorSimOptions::none();
  o.K = 6;
  o.detail_sigma = 0.15f;
  o.view_sample_jitter = 0.3f;
  auto v0 = simulate_priors(f.input(0), o), v1 = simulate_priors(f.input(1), o);
  auto mad = [&](const ImageU8& a, const ImageU8& b) {
    double s = 0;
    for (size_t i = 0; i < a.data.size(); ++i) s += std::abs(int(a.data[i]) - int(b.data[i]));
    return s / double(a.data.size());
  };
  double within = 0, across = 0;
  for (int k = 1; k < o.K; ++k) {
    within += mad(v0[0].albedo, v0[size_t(k)].albedo) / (o.K - 1);
    across += mad(v0[0].albedo, v1[size_t(k)].albedo) / (o.K - 1);
  }
  EXPECT_GT(within, 0.05);        // the samples are not identical ...
  EXPECT_LT(within, 0.5 * across);  // ... but much closer to each other than to another view
}

TEST(ViewPriors, ViewScaleErrorIsUndoneByAPerObjectAffineFit) {
  Fixture f;
  PriorSimOptions o = PriorSimOptions::none();
  o.K = 2;
  o.view_scale_sigma = 0.3f;
  o.view_channel_sigma = 0.1f;
  auto c = simulate_priors(f.input(), o);
  Image a = to_float(c[0].albedo);
  EXPECT_LT(psnr8(a, f.albedo), 35.0);
  EXPECT_GT(psnr8(fit_affine_per_object(a, f.albedo, f.ids), f.albedo), 40.0);
}

TEST(ViewPriors, HighlightsAreBakedOnlyOnGlossyPixelsAboveTheLocalShading) {
  Fixture f;
  for (size_t i = 0; i < f.shading.data.size(); ++i) f.shading.data[i] = 1.0f;
  // Spots of 3x the surrounding shading on the glossy object 2 and on the matte object 0.
  const int sx = 40, sy = 8, mx = 8;
  for (int y = sy - 1; y <= sy + 1; ++y)
    for (int dx = -1; dx <= 1; ++dx) {
      f.shading.data[size_t(y) * f.W + sx + dx] = 3.0f;
      f.shading.data[size_t(y) * f.W + mx + dx] = 3.0f;
    }
  PriorSimOptions o = PriorSimOptions::none();
  o.K = 1;
  o.highlight_bake = 0.5f;
  o.highlight_roughness = 0.4f;
  o.highlight_radius = 3;
  auto c = simulate_priors(f.input(), o);
  Image a = to_float(c[0].albedo);
  // Matte pixels (roughness >= 0.4) never change.
  for (size_t i = 0; i < f.ids.size(); ++i)
    if (f.ids[i] >= 0 && f.rough.data[i] >= 0.4f) {
      ASSERT_NEAR(a.data[3 * i], f.albedo.data[3 * i], 1.0f / 255);
    }
  // At the glossy spot's centre: + bake * gloss * excess * tone, excess = 3 / local mean - 1
  // over the 7x7 box (9 of 49 pixels at 3), tone = the albedo (metallic 1).
  const float local = (9 * 3.0f + 40 * 1.0f) / 49.0f, excess = 3.0f / local - 1.0f, gloss = 1 - 0.2f / 0.4f;
  Vec3f gt = rgb_at(f.albedo, sx, sy), got = rgb_at(a, sx, sy);
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(got[ch], gt[ch] * (1 + 0.5f * gloss * excess), 1.0f / 255) << ch;
  EXPECT_GT(got.x, gt.x + 0.05f);
}

TEST(ViewPriors, DetailPatternIsAGreyMultiplicativeImageSpaceTexture) {
  Fixture f;
  PriorSimOptions o = PriorSimOptions::none();
  o.K = 1;
  o.detail_sigma = 0.2f;
  o.detail_period = 4.0f;
  auto c = simulate_priors(f.input(), o);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int y = 0; y < 28; ++y)
    for (int x = 0; x < f.W; ++x) {
      Vec3f gt = rgb_at(f.albedo, x, y);
      const uint8_t* px = &c[0].albedo.data[(size_t(y) * f.W + x) * 3];
      float r0 = float(px[0]) / 255 / gt.x, r1 = float(px[1]) / 255 / gt.y, r2 = float(px[2]) / 255 / gt.z;
      if (std::max({px[0], px[1], px[2]}) >= 254) continue;  // clipped at 1
      ASSERT_NEAR(r0, r1, 0.04f);  // the same gain in every channel (luminance detail)
      ASSERT_NEAR(r0, r2, 0.04f);
      double l = std::log(r0);
      sum += l;
      sum2 += l * l;
      ++n;
    }
  double sd = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  EXPECT_GT(sd, 0.1);  // about detail_sigma (a unit-variance two-octave lattice noise)
  EXPECT_LT(sd, 0.3);
}

TEST(ViewPriors, WarpMovesTextureWithinObjectsOnly) {
  Fixture f;
  PriorSimOptions o = PriorSimOptions::none();
  o.K = 1;
  o.warp_px = 1.5f;
  auto c = simulate_priors(f.input(), o);
  Image a = to_float(c[0].albedo);
  // Every warped pixel is a blend of its own object's albedo values (no colour from another
  // object, nothing outside the object's range).
  std::map<int32_t, std::pair<Vec3f, Vec3f>> range;
  for (size_t i = 0; i < f.ids.size(); ++i) {
    if (f.ids[i] < 0) continue;
    Vec3f v = rgb_at(f.albedo, int(i % f.W), int(i / f.W));
    auto it = range.find(f.ids[i]);
    if (it == range.end()) range[f.ids[i]] = {v, v};
    else it->second = {vmin(it->second.first, v), vmax(it->second.second, v)};
  }
  int moved = 0;
  for (size_t i = 0; i < f.ids.size(); ++i) {
    if (f.ids[i] < 0) continue;
    Vec3f v = rgb_at(a, int(i % f.W), int(i / f.W)), gt = rgb_at(f.albedo, int(i % f.W), int(i / f.W));
    const auto& r = range[f.ids[i]];
    for (int ch = 0; ch < 3; ++ch) {
      ASSERT_GE(v[ch], r.first[ch] - 1.0f / 255);
      ASSERT_LE(v[ch], r.second[ch] + 1.0f / 255);
    }
    moved += std::abs(v.x - gt.x) > 2.0f / 255;
  }
  EXPECT_GT(moved, 100);  // the stripes moved
}

TEST(ViewPriors, ViewTintIsSmooth) {
  Fixture f;
  PriorSimOptions o = PriorSimOptions::none();
  o.K = 1;
  o.view_tint_sigma = 0.2f;
  auto c = simulate_priors(f.input(), o);
  // The ratio to the truth changes little between horizontal neighbours (a smooth field).
  float max_step = 0, spread_lo = 10, spread_hi = 0;
  for (int y = 0; y < 28; ++y)
    for (int x = 0; x + 1 < f.W; ++x) {
      auto ratio = [&](int xx) { return float(c[0].albedo.at(xx, y, 0)) / 255 / f.albedo.at(xx, y, 0); };
      if (x / 16 != (x + 1) / 16) continue;
      max_step = std::max(max_step, std::abs(ratio(x + 1) - ratio(x)));
      spread_lo = std::min(spread_lo, ratio(x));
      spread_hi = std::max(spread_hi, ratio(x));
    }
  EXPECT_LT(max_step, 0.06f);
  EXPECT_GT(spread_hi - spread_lo, 0.1f);
}

TEST(ViewPriors, FaithfulSamplesAreFreeOfTheViewLevelEffects) {
  Fixture f;
  PriorSimOptions with = PriorSimOptions{};  // the defaults: every view-level effect on
  with.K = 6;
  with.warp_px = 0.3f;
  // Probability 1: every sample is faithful, i.e. exactly the defaults with the view-level
  // image effects and the view's shading exponent switched off (streams are per effect).
  PriorSimOptions all = with, off = with;
  all.view_faithful_prob = 1.0f;
  off.highlight_bake = off.detail_sigma = off.warp_px = off.view_tint_sigma = off.view_shading_max = 0.0f;
  auto a = simulate_priors(f.input(), all), b = simulate_priors(f.input(), off);
  for (int k = 0; k < with.K; ++k) EXPECT_EQ(a[size_t(k)].albedo.data, b[size_t(k)].albedo.data) << "sample " << k;
  // Probability 0 is the default; in between, some (object, sample) pairs change and others do not.
  PriorSimOptions half = with;
  half.view_faithful_prob = 0.5f;
  auto base = simulate_priors(f.input(), with), h = simulate_priors(f.input(), half);
  int same = 0, differ = 0;
  for (int k = 0; k < with.K; ++k)
    for (int32_t obj : {0, 1}) {
      bool eq = true;
      for (size_t i = 0; i < f.ids.size(); ++i)
        if (f.ids[i] == obj)
          for (int c = 0; c < 3; ++c) eq = eq && base[size_t(k)].albedo.data[3 * i + c] == h[size_t(k)].albedo.data[3 * i + c];
      (eq ? same : differ) += 1;
    }
  EXPECT_GT(same, 0);
  EXPECT_GT(differ, 0);
}

TEST(ViewPriors, OptionsBySetPriorOption) {
  PriorSimOptions o = PriorSimOptions::none();
  EXPECT_TRUE(set_prior_option(o, "warp_px", "0.25"));
  EXPECT_FLOAT_EQ(o.warp_px, 0.25f);
  EXPECT_TRUE(set_prior_option(o, "view_tint_grid", "5"));
  EXPECT_EQ(o.view_tint_grid, 5);
  EXPECT_FALSE(set_prior_option(o, "no_such_option", "1"));
  EXPECT_THROW(set_prior_option(o, "warp_px", "abc"), std::invalid_argument);
  EXPECT_THROW(set_prior_option(o, "warp_px", "1x"), std::invalid_argument);
}


// FNV-1a over every byte of every candidate of views 0 and 3 of the fixture.
uint64_t candidates_hash(const PriorSimOptions& o) {
  Fixture f;
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const std::vector<uint8_t>& bytes) {
    for (uint8_t b : bytes) h = (h ^ b) * 1099511628211ull;
  };
  for (int view : {0, 3})
    for (const PriorCandidate& c : simulate_priors(f.input(view), o)) {
      mix(c.albedo.data);
      mix(c.roughness.data);
      mix(c.metallic.data);
    }
  return h;
}

// The value the simulator's defaults produced before the difficulty ladder existed
// (commit d3f60a3): the easy rung must keep every candidate byte.
constexpr uint64_t kDefaultsHashBeforeLadder = 8669924586670357902ull;

TEST(Difficulty, EasyReproducesTheDefaultsBitForBit) {
  EXPECT_EQ(candidates_hash(PriorSimOptions()), kDefaultsHashBeforeLadder);
  EXPECT_EQ(candidates_hash(PriorSimOptions::preset("easy")), kDefaultsHashBeforeLadder);
}

// The section-8 fields by name, so each can be switched on alone.
const std::vector<std::string> kHardFields = {"material_scale_sigma", "material_channel_sigma", "colour_shading",
                                              "bleed_px",             "tone_sigma",             "lowfreq_sigma",
                                              "gloss_metal_confusion"};

// The fixture with a chroma field (a warm light on the left half, a cool one on the right).
struct ColourFixture : Fixture {
  Image chroma{48, 32, 3};
  Vec3f warm{1.2f, 0.95f, 0.6f}, cool{0.8f, 1.0f, 1.4f};
  ColourFixture() {
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        Vec3f L = x < 24 ? warm : cool;
        set_rgb(chroma, x, y, L / luminance(L));
      }
  }
  PriorViewInput input(int view = 0) const {
    PriorViewInput in = Fixture::input(view);
    in.shading_chroma = &chroma;
    return in;
  }
};

uint64_t hash_candidates(const std::vector<PriorCandidate>& cands) {
  uint64_t h = 1469598103934665603ull;
  for (const PriorCandidate& c : cands)
    for (const auto* bytes : {&c.albedo.data, &c.roughness.data, &c.metallic.data})
      for (uint8_t b : *bytes) h = (h ^ b) * 1099511628211ull;
  return h;
}

TEST(Difficulty, EveryHardEffectIsOffAtZeroAndChangesTheOutputAlone) {
  ColourFixture f;
  PriorSimOptions easy = PriorSimOptions::preset("easy");
  const uint64_t easy_hash = hash_candidates(simulate_priors(f.input(), easy));
  // Every section-8 field is 0 on the easy rung (whose bytes the hash test above pins).
  PriorSimOptions zeroed = easy;
  for (const std::string& name : kHardFields) ASSERT_TRUE(set_prior_option(zeroed, name, "0")) << name;
  EXPECT_EQ(hash_candidates(simulate_priors(f.input(), zeroed)), easy_hash);
  for (const std::string& name : kHardFields) {
    PriorSimOptions one = easy;
    ASSERT_TRUE(set_prior_option(one, name, name == "bleed_px" ? "2" : (name == "gloss_metal_confusion" ? "1" : "0.3")));
    EXPECT_NE(hash_candidates(simulate_priors(f.input(), one)), easy_hash) << name << " changes nothing";
  }
}

TEST(Difficulty, PresetsByNameAndUnknownNamesListTheThree) {
  PriorSimOptions medium = PriorSimOptions::preset("medium"), hard = PriorSimOptions::preset("hard");
  EXPECT_GT(medium.tone_sigma, 0);
  EXPECT_GT(hard.tone_sigma, medium.tone_sigma);
  EXPECT_GT(hard.bleed_px, 0);
  try {
    PriorSimOptions::preset("extreme");
    FAIL() << "no error for an unknown difficulty";
  } catch (const std::invalid_argument& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("extreme"), std::string::npos) << m;
    EXPECT_NE(m.find("easy, medium or hard"), std::string::npos) << m;
  }
  PriorSimOptions o = PriorSimOptions::none();
  EXPECT_TRUE(set_prior_option(o, "bleed_px", "3"));
  EXPECT_EQ(o.bleed_px, 3);
  EXPECT_TRUE(set_prior_option(o, "colour_shading", "0.7"));
  EXPECT_FLOAT_EQ(o.colour_shading, 0.7f);
}

TEST(Difficulty, RungWithOverridesTakesOnlyTheFieldsAskedAwayFromTheirDefault) {
  PriorSimOptions rung = PriorSimOptions::preset("medium");
  rung.K = 7;
  rung.seed = 3;
  PriorSimOptions asked;  // the easy defaults: nothing overrides
  asked.K = 2;            // K and seed are not tunable fields: never taken
  asked.seed = 9;
  PriorSimOptions same = rung_with_overrides(rung, asked);
  std::vector<PriorOptionField> got = prior_option_fields(same), want = prior_option_fields(rung);
  for (size_t f = 0; f < got.size(); ++f) {
    if (got[f].f) {
      EXPECT_EQ(*got[f].f, *want[f].f) << got[f].name;
    } else {
      EXPECT_EQ(*got[f].i, *want[f].i) << got[f].name;
    }
  }
  EXPECT_EQ(same.K, 7);
  EXPECT_EQ(same.seed, 3u);
  asked.scale_sigma = 0.5f;     // a float away from its default: overrides
  asked.bleed_px = 2;           // an int away from its default: overrides medium's 1
  asked.colour_shading = 0.0f;  // at its default: medium's 0.7 stays
  const PriorSimOptions out = rung_with_overrides(rung, asked);
  EXPECT_EQ(out.scale_sigma, 0.5f);
  EXPECT_EQ(out.bleed_px, 2);
  EXPECT_EQ(out.colour_shading, rung.colour_shading);
  EXPECT_EQ(out.tone_sigma, rung.tone_sigma);
  EXPECT_EQ(out.K, 7);
}

// Per object, the mean of log(candidate / truth) per channel over bright pixels.
std::map<int32_t, Vec3f> mean_log_ratio(const PriorCandidate& c, const Fixture& f) {
  std::map<int32_t, std::pair<Vec3f, int>> acc;
  for (size_t i = 0; i < f.ids.size(); ++i) {
    if (f.ids[i] < 0) continue;
    Vec3f r;
    bool ok = true;
    for (int ch = 0; ch < 3; ++ch) {
      float t = f.albedo.data[3 * i + ch], v = c.albedo.data[3 * i + ch] / 255.0f;
      ok &= t > 0.1f && v > 0.02f && v < 0.99f;
      r[ch] = std::log(std::max(v, 1e-3f) / std::max(t, 1e-3f));
    }
    if (!ok) continue;
    acc[f.ids[i]].first += r;
    acc[f.ids[i]].second += 1;
  }
  std::map<int32_t, Vec3f> out;
  for (auto& [id, a] : acc) out[id] = a.first / float(a.second);
  return out;
}

TEST(HardPriors, MaterialBiasIsTheSameInEveryViewAndSampleAndOffTheTruth) {
  Fixture f;
  PriorSimOptions o = only([](PriorSimOptions& p) {
    p.material_scale_sigma = 0.2f;
    p.material_channel_sigma = 0.15f;
  });
  std::map<int32_t, Vec3f> first;
  for (int view : {0, 3, 11})
    for (const PriorCandidate& c : simulate_priors(f.input(view), o)) {
      std::map<int32_t, Vec3f> r = mean_log_ratio(c, f);
      ASSERT_EQ(r.size(), 3u);
      if (first.empty()) first = r;
      for (auto& [id, v] : r)
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(v[ch], first[id][ch], 0.01) << "object " << id << " view " << view;
    }
  // Not centred on the truth: each object is off by its own gain, the analytic one.
  for (auto& [id, v] : first) {
    Vec3f expected = material_log_bias(o, id);
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(v[ch], expected[ch], 0.01);
    EXPECT_GT(std::fabs(v[0]) + std::fabs(v[1]) + std::fabs(v[2]), 0.03);
  }
  EXPECT_GT(std::fabs(first[0][0] - first[1][0]) + std::fabs(first[0][2] - first[2][2]), 0.02);
  // Another scene seed is another estimator: other biases.
  PriorSimOptions other = o;
  other.seed = 7;
  EXPECT_NE(material_log_bias(other, 0)[0], material_log_bias(o, 0)[0]);
}

TEST(HardPriors, ChromaFromHdrIsTheLightsColourAtUnitLuminance) {
  Fixture f;
  Image hdr(f.W, f.H, 3);
  const Vec3f L(3.0f, 2.0f, 1.0f);  // a warm light, 2x exposure on top
  for (int y = 0; y < f.H; ++y)
    for (int x = 0; x < f.W; ++x) set_rgb(hdr, x, y, rgb_at(f.albedo, x, y) * L * (x < 24 ? 2.0f : 1.0f));
  Image chroma = shading_chroma_from_hdr(hdr, f.albedo, nullptr, &f.ids, 2);
  const Vec3f expected = L / luminance(L);
  for (int y = 0; y < 28; ++y)
    for (int x = 0; x < f.W; ++x) {
      Vec3f c = rgb_at(chroma, x, y);
      for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(c[ch], expected[ch], 1e-4) << x << "," << y;
    }
}

TEST(HardPriors, ColouredShadingShiftsChromaTowardTheLights) {
  ColourFixture f;
  PriorSimOptions o = only([](PriorSimOptions& p) { p.colour_shading = 1.0f; });
  const float beta = view_colour_shading(o, 0);
  EXPECT_GE(beta, 0.5f);
  EXPECT_LE(beta, 1.5f);
  for (const PriorCandidate& c : simulate_priors(f.input(0), o)) {
    int warmer = 0, cooler = 0, n = 0;
    for (int y = 0; y < 28; ++y)
      for (int x = 0; x < f.W; ++x) {
        size_t i = size_t(y) * f.W + x;
        Vec3f t = rgb_at(f.albedo, x, y);
        Vec3f v(c.albedo.data[3 * i] / 255.0f, c.albedo.data[3 * i + 1] / 255.0f, c.albedo.data[3 * i + 2] / 255.0f);
        if (t.z < 0.15f || v.x >= 0.99f) continue;
        // The analytic value: truth x chroma^beta per channel.
        Vec3f L = rgb_at(f.chroma, x, y);
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(v[ch], t[ch] * std::pow(L[ch], beta), 0.5f / 255 + 1e-4f);
        const double red_blue_truth = t.x / t.z, red_blue = v.x / v.z;
        (x < 24 ? warmer : cooler) += x < 24 ? red_blue > red_blue_truth : red_blue < red_blue_truth;
        ++n;
      }
    EXPECT_GT(n, 200);
    EXPECT_EQ(warmer + cooler, n);  // warmer under the warm light, cooler under the cool one
  }
}

TEST(HardPriors, BleedingChangesPixelsOnlyNearBoundaries) {
  Fixture f;
  const int r = 2;
  PriorSimOptions o = only([](PriorSimOptions& p) { p.bleed_px = 2; });
  auto cands = simulate_priors(f.input(), o);
  int changed_near = 0, near = 0;
  for (int y = 0; y < f.H; ++y)
    for (int x = 0; x < f.W; ++x) {
      size_t i = size_t(y) * f.W + x;
      bool is_near = false;
      Vec3f box(0.0f);
      int count = 0;
      for (int yy = std::max(0, y - r); yy <= std::min(f.H - 1, y + r); ++yy)
        for (int xx = std::max(0, x - r); xx <= std::min(f.W - 1, x + r); ++xx) {
          is_near |= f.ids[size_t(yy) * f.W + xx] != f.ids[i];
          box += rgb_at(f.albedo, xx, yy);
          ++count;
        }
      box = box / float(count);
      for (int ch = 0; ch < 3; ++ch) {
        const uint8_t got = cands[0].albedo.data[3 * i + ch];
        if (!is_near) {
          ASSERT_EQ(got, quantize8(f.albedo.data[3 * i + ch])) << "far pixel " << x << "," << y << " changed";
        } else {
          // the mask-blind box mean (to a level: the sums round differently)
          ASSERT_NEAR(int(got), int(quantize8(box[ch])), 1) << "band pixel " << x << "," << y;
          ++near;
          changed_near += got != quantize8(f.albedo.data[3 * i + ch]);
        }
      }
    }
  EXPECT_GT(near, 300);
  EXPECT_GT(changed_near, near / 2);
}

TEST(HardPriors, ToneCurveIsSharedByTheViewAndOutsideTheAffineModel) {
  Fixture f;
  // Independent ramps per channel inside each object, so that a curve is neither a map between
  // two stripe values nor, on a one-parameter family of colours, a mix of the three channels.
  for (int y = 0; y < f.H; ++y)
    for (int x = 0; x < f.W; ++x)
      if (f.ids[size_t(y) * f.W + x] >= 0)
        set_rgb(f.albedo, x, y,
                Vec3f(0.1f + 0.8f * float(x % 16) / 15.0f, 0.1f + 0.8f * float(y) / 27.0f,
                      0.1f + 0.8f * float((x + 2 * y) % 7) / 6.0f));
  PriorSimOptions o = only([](PriorSimOptions& p) { p.tone_sigma = 0.5f; });
  auto view0 = simulate_priors(f.input(0), o), view1 = simulate_priors(f.input(1), o);
  for (const PriorCandidate& c : view0) EXPECT_EQ(c.albedo.data, view0[0].albedo.data);  // shared (jitter 0)
  EXPECT_NE(view1[0].albedo.data, view0[0].albedo.data);
  // The analytic curve at every pixel.
  for (size_t i = 0; i < f.ids.size(); ++i) {
    if (f.ids[i] < 0) continue;
    ToneCurve t = draw_tone_curve(o, 0, 0, f.ids[i]);
    Vec3f expected = t.apply(Vec3f(f.albedo.data[3 * i], f.albedo.data[3 * i + 1], f.albedo.data[3 * i + 2]));
    for (int ch = 0; ch < 3; ++ch) ASSERT_EQ(view0[0].albedo.data[3 * i + ch], quantize8(expected[ch]));
  }
  // A per-object affine fit cannot undo it (it undoes a pure gain to > 40 dB, see above).
  double fitted = psnr8(fit_affine_per_object(to_float(view0[0].albedo), f.albedo, f.ids), f.albedo);
  EXPECT_LT(fitted, 40.0);
  // The curve itself: gamma 2 is x^2; the S-curve keeps 0, 1/2 and 1 and is monotonic.
  ToneCurve g;
  g.gamma = Vec3f(2.0f);
  EXPECT_NEAR(g.apply(Vec3f(0.3f)).x, 0.09f, 1e-6);
  ToneCurve sc;
  sc.s = Vec3f(0.9f);
  EXPECT_NEAR(sc.apply(Vec3f(0.5f)).x, 0.5f, 1e-6);
  EXPECT_NEAR(sc.apply(Vec3f(1.0f)).x, 1.0f, 1e-6);
  EXPECT_LT(sc.apply(Vec3f(0.25f)).x, 0.25f);  // darker shadows, brighter highlights
  EXPECT_GT(sc.apply(Vec3f(0.75f)).x, 0.75f);
  for (float x = 0; x < 1; x += 0.01f) EXPECT_LT(sc.apply(Vec3f(x)).x, sc.apply(Vec3f(x + 0.01f)).x);
}

TEST(HardPriors, LowFrequencyFieldIsSmoothColouredAndSharedByTheView) {
  Fixture f;
  PriorSimOptions o = only([](PriorSimOptions& p) {
    p.lowfreq_sigma = 0.2f;
    p.lowfreq_period = 16.0f;
  });
  auto view0 = simulate_priors(f.input(0), o), view1 = simulate_priors(f.input(1), o);
  for (const PriorCandidate& c : view0) EXPECT_EQ(c.albedo.data, view0[0].albedo.data);
  EXPECT_NE(view1[0].albedo.data, view0[0].albedo.data);
  // log(candidate / truth) per channel: smooth (small steps between neighbours), with a
  // range well above the steps, and different per channel (coloured).
  double max_step = 0, lo = 1e9, hi = -1e9, channel_diff = 0;
  for (int y = 0; y < 28; ++y)
    for (int x = 0; x + 1 < f.W; ++x) {
      size_t i = size_t(y) * f.W + x;
      if (f.ids[i + 1] < 0 || f.albedo.data[3 * i] < 0.25f || f.albedo.data[3 * (i + 1)] < 0.25f) continue;
      auto lr = [&](size_t j, int ch) {
        return std::log((view0[0].albedo.data[3 * j + ch] / 255.0) / f.albedo.data[3 * j + ch]);
      };
      max_step = std::max(max_step, std::fabs(lr(i, 0) - lr(i + 1, 0)));
      lo = std::min(lo, lr(i, 0));
      hi = std::max(hi, lr(i, 0));
      channel_diff = std::max(channel_diff, std::fabs(lr(i, 0) - lr(i, 1)));
    }
  EXPECT_GT(hi - lo, 0.25);
  EXPECT_LT(max_step, 0.12);
  EXPECT_GT(channel_diff, 0.05);
}

TEST(HardPriors, GlossMetalConfusionFlipsOnlyGlossyDielectricsAndMetals) {
  Fixture f;
  for (size_t i = 0; i < f.ids.size(); ++i)
    if (f.ids[i] == 1) f.rough.data[i] = 0.1f;  // object 1: a glossy dielectric; 0 rough, 2 metal
  PriorSimOptions always = only([](PriorSimOptions& p) { p.gloss_metal_confusion = 1.0f; });
  for (const PriorCandidate& c : simulate_priors(f.input(), always))
    for (size_t i = 0; i < f.ids.size(); ++i) {
      const uint8_t expected = f.ids[i] == 1 ? 255 : (f.ids[i] == 2 ? 0 : quantize8(f.metal.data[i]));
      ASSERT_EQ(c.metallic.data[i], expected) << "object " << f.ids[i];
      ASSERT_EQ(c.roughness.data[i], quantize8(f.rough.data[i]));
      ASSERT_EQ(c.albedo.data[3 * i], quantize8(f.albedo.data[3 * i]));
    }
  // At p = 0.5: per (view, object), shared by the view's samples; flipped in some views only.
  PriorSimOptions half = only([](PriorSimOptions& p) { p.gloss_metal_confusion = 0.5f; });
  int flipped = 0;
  const int views = 40;
  const size_t glossy_pixel = 16 + 3;  // object 1
  for (int v = 0; v < views; ++v) {
    auto cands = simulate_priors(f.input(v), half);
    for (const PriorCandidate& c : cands) ASSERT_EQ(c.metallic.data[glossy_pixel], cands[0].metallic.data[glossy_pixel]);
    flipped += cands[0].metallic.data[glossy_pixel] == 255;
  }
  EXPECT_GT(flipped, 8);
  EXPECT_LT(flipped, 32);
}

}  // namespace
}  // namespace iif::synth
