#include "synth/priors.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/image_io.h"
#include "synth/calibration.h"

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

}  // namespace
}  // namespace iif::synth
