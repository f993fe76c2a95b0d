#include "eval/render_metrics.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include <cmath>
#include <random>

#include "core/image_io.h"
#include "eval/material_metrics.h"

namespace iif {
namespace {

Image constant(int w, int h, float v) { return Image(w, h, 3, v); }

TEST(EmissionScores, IouOfOverlappingSquaresMatchesCounting) {
  // pred emits on columns [0, 6), truth on [4, 10) of a 10 x 4 image: |A n B| = 2*4, |A u B| = 10*4.
  Image pred(10, 4, 3, 0.0f), truth(10, 4, 3, 0.0f);
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 6; ++x) set_rgb(pred, x, y, Vec3f(5.0f));
    for (int x = 4; x < 10; ++x) set_rgb(truth, x, y, Vec3f(0, 0, 2.0f));  // one channel suffices
  }
  EmissionScores s = emission_scores({pred}, {truth});
  EXPECT_DOUBLE_EQ(s.intersection, 8);
  EXPECT_DOUBLE_EQ(s.uni, 40);
  EXPECT_DOUBLE_EQ(s.iou, 0.2);
}

TEST(EmissionScores, IouIsPooledOverViews) {
  // View 0: perfect 4-pixel match; view 1: prediction misses 4 true pixels. Pooled: 4 / 8.
  Image p0(2, 2, 3, 1.0f), t0(2, 2, 3, 1.0f), p1(2, 2, 3, 0.0f), t1(2, 2, 3, 1.0f);
  EXPECT_DOUBLE_EQ(emission_scores({p0, p1}, {t0, t1}).iou, 0.5);
}

// View by view (what eval.render_metrics does, keeping no maps): the same sums in the same order.
TEST(EmissionScores, SumsViewByViewEqualTheScoresOfAllViews) {
  Image p0(3, 2, 3, 0.0f), t0(3, 2, 3, 0.0f), p1(3, 2, 1, 0.0f), t1(3, 2, 3, 0.0f);
  p0.at(0, 0, 0) = 2.0f, t0.at(0, 0, 1) = 1.5f, t0.at(2, 1, 2) = 0.7f;
  p1.at(1, 1, 0) = 0.3f, t1.at(1, 1, 0) = 0.4f, t1.at(2, 0, 1) = 3.0f;
  const EmissionScores all = emission_scores({p0, p1}, {t0, t1});
  EmissionScoreSums sums;
  sums.add(p0, t0);
  sums.add(p1, t1);
  EXPECT_EQ(sums.views(), 2u);
  const EmissionScores s = sums.scores();
  EXPECT_EQ(s.iou, all.iou);
  EXPECT_EQ(s.log_l2, all.log_l2);
  EXPECT_EQ(s.intersection, all.intersection);
  EXPECT_GT(s.log_l2, 0.0);
  EXPECT_LT(s.iou, 1.0);
  try {
    sums.add(Image(2, 2, 3, 0.0f), t0);
    FAIL() << "a size mismatch must throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("view 2"), std::string::npos) << e.what();
  }
}

TEST(EmissionScores, BothEmptyIsPerfect) {
  EmissionScores s = emission_scores({constant(3, 3, 0)}, {constant(3, 3, 0)});
  EXPECT_DOUBLE_EQ(s.iou, 1.0);
  EXPECT_DOUBLE_EQ(s.log_l2, 0.0);
}

TEST(EmissionScores, LogL2MatchesClosedForm) {
  // Every channel: ln(1 + 3) - ln(1 + 1) = ln 2, so the mean square is ln(2)^2.
  EmissionScores s = emission_scores({constant(4, 2, 3.0f)}, {constant(4, 2, 1.0f)});
  EXPECT_NEAR(s.log_l2, std::log(2.0) * std::log(2.0), 1e-9);
  // Half of the pixels differ (E = e - 1 vs 0): mean = 0.5 * 1^2.
  Image p(2, 1, 3, 0.0f), t(2, 1, 3, 0.0f);
  set_rgb(p, 0, 0, Vec3f(float(std::exp(1.0) - 1.0)));
  EXPECT_NEAR(emission_scores({p}, {t}).log_l2, 0.5, 1e-6);
}

TEST(EmissionScores, NonFiniteAndNegativeCountAsZero) {
  Image p(1, 1, 3, 0.0f), t(1, 1, 3, 0.0f);
  set_rgb(p, 0, 0, Vec3f(NAN, -1.0f, INFINITY));
  EmissionScores s = emission_scores({p}, {t});
  EXPECT_TRUE(std::isfinite(s.log_l2));
  EXPECT_DOUBLE_EQ(s.iou, 1.0);
}

TEST(EmissionScores, SizeMismatchThrows) {
  EXPECT_THROW(emission_scores({constant(2, 2, 0)}, {constant(3, 2, 0)}), std::invalid_argument);
  EXPECT_THROW(emission_scores({constant(2, 2, 0)}, {}), std::invalid_argument);
}

TEST(LdrFromRadiance, AppliesExposureClipCurveAndQuantisation) {
  Image l(2, 1, 3, 0.0f);
  set_rgb(l, 0, 0, Vec3f(0.125f));
  set_rgb(l, 1, 0, Vec3f(10.0f));
  Image out = ldr_from_radiance(l, 2.0f, Crf::gamma(2.0f, 1025).table());  // sqrt(0.25) = 0.5
  EXPECT_NEAR(out.at(0, 0, 0), quantize8(0.5f) / 255.0f, 2.0 / 255.0);
  EXPECT_FLOAT_EQ(out.at(1, 0, 2), 1.0f);
  Image h = hdr_for_comparison(l, 2.0f);
  EXPECT_FLOAT_EQ(h.at(0, 0, 1), quantize8(0.25f) / 255.0f);
}

}  // namespace
}  // namespace iif

namespace iif {
namespace {
TEST(RenderPsnrSsim, KnownValues) {
  Image a(16, 16, 1, 0.5f), b(16, 16, 1, 0.5f);
  EXPECT_DOUBLE_EQ(score(a, b).psnr, 100.0);
  EXPECT_NEAR(score(a, b).ssim, 1.0, 1e-12);
  // Constant offset of 10/255: MSE = (10/255)^2 -> PSNR = 20 log10(25.5).
  for (auto& v : b.data) v = 0.5f + 10.0f / 255.0f;
  EXPECT_NEAR(score(a, b).psnr, 20.0 * std::log10(25.5), 1e-5);  // float quantisation
  // Constant images: SSIM reduces to the luminance term (2 ma mb + C1) / (ma^2 + mb^2 + C1).
  double ma = quantize8(0.5f) / 255.0, mb = quantize8(0.5f + 10.0f / 255.0f) / 255.0;
  EXPECT_NEAR(score(a, b).ssim, (2 * ma * mb + 1e-4) / (ma * ma + mb * mb + 1e-4), 1e-6);
}
}  // namespace
}  // namespace iif

// The debiased re-render metric (eval/material_metrics.h: mse_debiased, ssim_debiased) on an
// analytic case: a known prediction mu = truth + delta, and two renders of it a = mu + n1,
// b = mu + n2 with independent Gaussian noise of standard deviation sigma.
namespace iif {
namespace {

struct NoisyPair {
  Image truth, mu, a, b;
};

// truth: a smooth pattern in [0.2, 0.8]; delta = +-d in a checkerboard of 4-pixel cells, so the
// true MSE is exactly d^2.
NoisyPair noisy_pair(int w, int h, double d, double sigma, uint32_t seed) {
  NoisyPair p{Image(w, h, 3), Image(w, h, 3), Image(w, h, 3), Image(w, h, 3)};
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const double t = 0.5 + 0.3 * std::sin(0.3 * x + 0.7 * c) * std::cos(0.2 * y);
        const double delta = ((x / 4 + y / 4) % 2 ? d : -d);
        p.truth.at(x, y, c) = float(t);
        p.mu.at(x, y, c) = float(t + delta);
        p.a.at(x, y, c) = float(t + delta + noise(rng));
        p.b.at(x, y, c) = float(t + delta + noise(rng));
      }
  return p;
}

TEST(RenderDebiasedMetric, MseRecoversTheNoiseFreeErrorThePlainOneIsBiasedBySigmaSquared) {
  const int w = 64, h = 64;
  const double d = 0.03, sigma = 0.05, n = double(w) * h * 3;
  const double true_mse = d * d, s2 = sigma * sigma;
  // Per value, (delta + n1)(delta + n2) has mean delta^2 and variance 2 delta^2 sigma^2 + sigma^4;
  // (delta + n)^2 has mean delta^2 + sigma^2 and variance 4 delta^2 sigma^2 + 2 sigma^4. Five
  // standard errors of the mean over n values: a false failure has probability < 1e-6.
  const double tol_debiased = 5 * std::sqrt((2 * true_mse * s2 + s2 * s2) / n);
  const double tol_plain = 5 * std::sqrt((4 * true_mse * s2 + 2 * s2 * s2) / n);
  for (uint32_t seed : {1u, 2u, 3u}) {
    const NoisyPair p = noisy_pair(w, h, d, sigma, seed);
    ASSERT_NEAR(mse(p.mu, p.truth), true_mse, 1e-9);
    EXPECT_NEAR(mse_debiased(p.a, p.b, p.truth), true_mse, tol_debiased) << "seed " << seed;
    EXPECT_NEAR(mse(p.a, p.truth), true_mse + s2, tol_plain) << "seed " << seed;
    // The plain metric of the mean of a and b (the image the re-render writes) still carries
    // sigma^2 / 2: the debiased estimate is not just more samples.
    Image m = p.a;
    for (size_t i = 0; i < m.data.size(); ++i) m.data[i] = 0.5f * (p.a.data[i] + p.b.data[i]);
    EXPECT_NEAR(mse(m, p.truth), true_mse + s2 / 2, tol_plain) << "seed " << seed;
  }
}

TEST(RenderDebiasedMetric, EqualsThePlainMetricWithoutNoise) {
  const NoisyPair p = noisy_pair(32, 24, 0.02, 0.05, 7);
  EXPECT_DOUBLE_EQ(mse_debiased(p.a, p.a, p.truth), mse(p.a, p.truth));
  EXPECT_NEAR(ssim_debiased(p.a, p.a, p.truth), ssim(p.a, p.truth), 1e-12);
  const ImageScores plain = score(p.a, p.truth), deb = score_debiased(p.a, p.a, p.truth);
  EXPECT_DOUBLE_EQ(deb.psnr, plain.psnr);
  EXPECT_NEAR(deb.ssim, plain.ssim, 1e-12);
}

TEST(RenderDebiasedMetric, SsimIsCloserToTheNoiseFreeSsimThanThePlainOne) {
  // Not an exact identity (a ratio of unbiased moments): measured on this case the debiased SSIM
  // is 0.922 against the noise-free 0.920 while the noise of the mean of a and b lowers the plain
  // one to 0.831; the test asks for a tenth of the plain metric's error.
  const NoisyPair p = noisy_pair(96, 96, 0.03, 0.05, 11);
  const double truth_ssim = ssim(p.mu, p.truth);
  Image m = p.a;
  for (size_t i = 0; i < m.data.size(); ++i) m.data[i] = 0.5f * (p.a.data[i] + p.b.data[i]);
  const double plain_err = std::fabs(ssim(m, p.truth) - truth_ssim);
  const double debiased_err = std::fabs(ssim_debiased(p.a, p.b, p.truth) - truth_ssim);
  EXPECT_GT(plain_err, 0.05);
  EXPECT_LT(debiased_err, 0.1 * plain_err);
}

TEST(RenderDebiasedMetric, PsnrThroughEightBitQuantisation) {
  // score_debiased quantises a, b and the truth as score() does; with noise far above one 8-bit
  // step the quantisation is dithered and adds ~1/(12 * 255^2) ≈ 1.3e-6 to a 9e-4 MSE.
  const NoisyPair p = noisy_pair(64, 64, 0.03, 0.05, 5);
  // Measured: noise-free 30.44 dB (20 log10(1/0.03) = 30.46 before quantisation), debiased
  // 30.50, plain 24.62.
  const double noise_free = score(p.mu, p.truth).psnr;
  EXPECT_NEAR(score_debiased(p.a, p.b, p.truth).psnr, noise_free, 0.3);
  EXPECT_LT(score(p.a, p.truth).psnr, noise_free - 3.0);  // sigma^2 = 2.5e-3 on top of 9e-4
}

TEST(RenderDebiasedMetric, SizeMismatchThrows) {
  Image a(16, 16, 3, 0.5f), b(16, 16, 3, 0.5f), t(16, 12, 3, 0.5f);
  EXPECT_THROW(mse_debiased(a, b, t), std::invalid_argument);
  EXPECT_THROW(ssim_debiased(a, t, a), std::invalid_argument);
}

TEST(RenderJackknifeMetric, RemovesTheToneCurvesBiasThatTheDebiasedMetricKeeps) {
  // Radiance quarters q_k = mu + noise, compared through a gamma curve g (concave: a noisy mean
  // reads darker, E g(h) = g(mu) + g''(mu) var / 2). The truth is g(mu) + 0.05 everywhere, so the
  // curve's bias on the prediction enters the MSE through the cross term. From the same four
  // quarters, the two-halves estimate keeps that bias and the jackknife's removes it.
  const int w = 256, h = 256;
  const double d = 0.05, sigma = 0.08;  // per quarter
  auto g = [](double x) { return std::pow(std::clamp(x, 0.0, 1.0), 1 / 2.2); };
  auto map = [&](const Image& radiance) {
    Image out = radiance;
    for (float& v : out.data) v = float(g(v));
    return out;
  };
  auto mean = [](const Image& a, const Image& b) {
    Image m = a;
    for (size_t i = 0; i < m.data.size(); ++i) m.data[i] = 0.5f * (a.data[i] + b.data[i]);
    return m;
  };
  double halves_bias = 0, jack_bias = 0;
  const int seeds = 4;
  for (int seed = 0; seed < seeds; ++seed) {
    std::mt19937 rng(17 + seed);
    std::normal_distribution<double> noise(0.0, sigma);
    Image truth(w, h, 3), noise_free(w, h, 3);
    std::vector<Image> q(4, Image(w, h, 3));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c) {
          const double mu = 0.35 + 0.15 * std::sin(0.3 * x + 0.7 * c) * std::cos(0.2 * y);
          noise_free.at(x, y, c) = float(g(mu));
          truth.at(x, y, c) = float(g(mu) + d);
          for (Image& part : q) part.at(x, y, c) = float(mu + noise(rng));
        }
    const Image h0 = mean(q[0], q[1]), h1 = mean(q[2], q[3]);
    const double target = mse(noise_free, truth);  // d^2
    const double halves = mse_debiased(map(h0), map(h1), truth);
    const Image j0 = jackknife_corrected(map(h0), map(q[0]), map(q[1]));
    const Image j1 = jackknife_corrected(map(h1), map(q[2]), map(q[3]));
    const double jack = mse_debiased(j0, j1, truth);
    std::printf("seed %d: noise-free MSE %.4e, two halves %.4e, jackknife %.4e\n", seed, target, halves, jack);
    halves_bias += (halves - target) / seeds;
    jack_bias += (jack - target) / seeds;
  }
  // Measured: the halves 2.4e-4 above d^2 = 2.5e-3 (the curve's bias on the prediction, times
  // 2d), the jackknife 2.4e-5 below it: a tenth, what is left being the O(1/k^2) term the
  // jackknife does not cancel (this noise, 0.08 per quarter, is far above a render's).
  EXPECT_GT(halves_bias, 1.5e-4);
  EXPECT_LT(std::abs(jack_bias), 0.2 * halves_bias);
  const Image any(8, 8, 3);
  EXPECT_THROW(jackknife_corrected(any, Image(4, 4, 3), any), std::invalid_argument);
}

TEST(RerenderViews, StrideThenAtMostMaxViewsSpreadEvenly) {
  using V = std::vector<size_t>;
  EXPECT_EQ(rerender_views(32, 8, 4), (V{0, 8, 16, 24}));  // the demo: the cap changes nothing
  EXPECT_EQ(rerender_views(24, 8, 4), (V{0, 8, 16}));
  EXPECT_EQ(rerender_views(5, 1, 10), (V{0, 1, 2, 3, 4}));
  // 200 views at stride 8 are 25; four of them, the floor(i 25 / 4)-th: 0, 6, 12, 18.
  EXPECT_EQ(rerender_views(200, 8, 4), (V{0, 48, 96, 144}));
  EXPECT_EQ(rerender_views(10, 1, 3), (V{0, 3, 6}));
  EXPECT_TRUE(rerender_views(0, 8, 4).empty());
  EXPECT_THROW(rerender_views(10, 0, 4), std::invalid_argument);
  EXPECT_THROW(rerender_views(10, 1, 0), std::invalid_argument);
  // With views off (the brackets): 24 views and 24 brackets after them score the 24's views; one
  // bracket in four among 32 views (1, 5, 9, ...) leaves 0, 8, 16, 24 as they were.
  std::vector<uint8_t> normal(48, 1);
  std::fill(normal.begin() + 24, normal.end(), uint8_t(0));
  EXPECT_EQ(rerender_views(48, 8, 4), (V{0, 8, 24, 32}));
  EXPECT_EQ(rerender_views(normal, 48, 8, 4), (V{0, 8, 16}));
  std::vector<uint8_t> every_fourth(32, 1);
  for (size_t v = 1; v < 32; v += 4) every_fourth[v] = 0;
  EXPECT_EQ(rerender_views(every_fourth, 32, 8, 4), (V{0, 8, 16, 24}));
  std::vector<uint8_t> odd(10, 0);  // views 1, 3, 5, 7, 9 on; the strided 0, 2, 4, 6, 8 are off
  for (size_t v = 1; v < 10; v += 2) odd[v] = 1;
  EXPECT_TRUE(rerender_views(odd, 10, 2, 4).empty());
  EXPECT_EQ(rerender_views(odd, 10, 1, 3), (V{1, 3, 7}));  // of 1 3 5 7 9 the floor(i 5 / 3)-th: 0, 1, 3
  EXPECT_EQ(rerender_views({}, 24, 8, 4), rerender_views(24, 8, 4));
  EXPECT_THROW(rerender_views(odd, 9, 2, 4), std::invalid_argument);
}

}  // namespace
}  // namespace iif
