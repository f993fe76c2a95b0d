#include "synth/priors.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace iif::synth
