#include "eval/render_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/image_io.h"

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
  EXPECT_DOUBLE_EQ(render_psnr(a, b), 100.0);
  EXPECT_NEAR(render_ssim(a, b), 1.0, 1e-12);
  // Constant offset of 10/255: MSE = (10/255)^2 -> PSNR = 20 log10(25.5).
  for (auto& v : b.data) v = 0.5f + 10.0f / 255.0f;
  EXPECT_NEAR(render_psnr(a, b), 20.0 * std::log10(25.5), 1e-5);  // float quantisation
  // Constant images: SSIM reduces to the luminance term (2 ma mb + C1) / (ma^2 + mb^2 + C1).
  double ma = quantize8(0.5f) / 255.0, mb = quantize8(0.5f + 10.0f / 255.0f) / 255.0;
  EXPECT_NEAR(render_ssim(a, b), (2 * ma * mb + 1e-4) / (ma * ma + mb * mb + 1e-4), 1e-6);
}
}  // namespace
}  // namespace iif
