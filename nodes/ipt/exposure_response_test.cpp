#include "ipt/exposure_response.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"
#include "render/crf.h"

using namespace iif;
using namespace iif::ipt;

namespace {

// A response unlike a power law, shaped like the Cycles rooms' (f(0.1) 0.39-0.50, f^-1(0.99)
// ~0.96): a power law with a different exponent per channel through an exponential shoulder,
// f(1) = 1.
float shoulder(int c, float x) {
  const float y = std::pow(std::clamp(x, 0.0f, 1.0f), 1.0f / (2.0f + 0.4f * float(c)));
  return (1 - std::exp(-y)) / (1 - std::exp(-1.0f));
}

CrfTable shoulder_table() {
  CrfTable t;
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 1024; ++i) t.curve[c].push_back(shoulder(c, float(i) / 1023));
  return t;
}

// Surface points of log-uniform radiance, each seen in `per_point` views at random exposures of
// the given ones, read through the shoulder response and 8-bit quantisation; `outliers` of the
// readings come from elsewhere (a specular highlight, a misregistration).
std::vector<ExposureGroup> synthetic_groups(const std::vector<float>& exposures, size_t n, float outliers, uint64_t seed,
                                            int per_point = 4) {
  Pcg32 rng(seed, 1);
  auto read = [](int c, float x) { return std::round(shoulder(c, x) * 255) / 255; };
  std::vector<ExposureGroup> groups;
  for (size_t i = 0; i < n; ++i) {
    const Vec3f X(std::exp(-4.5f * rng.uniform()), std::exp(-4.5f * rng.uniform()), std::exp(-4.5f * rng.uniform()));
    ExposureGroup g;
    for (int v = 0; v < per_point; ++v) {
      const float e = exposures[size_t(rng.uniform() * float(exposures.size())) % exposures.size()];
      Vec3f p;
      for (int c = 0; c < 3; ++c) p[c] = rng.uniform() < outliers ? rng.uniform() : read(c, e * X[c] / 6);
      g.pixels.push_back(p);
      g.log_exposure.push_back(std::log(e));
    }
    groups.push_back(g);
  }
  return groups;
}

}  // namespace

TEST(ExposureResponse, RecoversAShoulderResponseThatIsNoPowerLaw) {
  const std::vector<float> exposures{1.5f, 2.2f, 3.0f, 4.1f, 5.7f};
  const auto groups = synthetic_groups(exposures, 20000, 0.05f, 3);
  ExposureResponse r = solve_exposure_response(groups, std::log(5.7 / 1.5), ExposureResponseOptions{});
  ASSERT_TRUE(r.determined) << r.why;
  const CrfTable truth = shoulder_table();
  const double guess = crf_l2(MonotoneCrf::gamma(2.2f).table(), truth);
  const double got = crf_l2(r.crf.table(), truth);
  EXPECT_LT(got, 1e-4) << "gamma-2.2 guess " << guess;
  EXPECT_LT(got, guess / 10);
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(r.readings[size_t(c)], 40000u);
    EXPECT_NEAR(r.crf.apply(c, 0.3f), shoulder(c, 0.3f), 0.02) << "channel " << c;
  }
}

TEST(ExposureResponse, EqualExposuresDetermineNothingAndSaySo) {
  const auto groups = synthetic_groups({2.0f, 2.05f}, 20000, 0.0f, 4);
  ExposureResponse r = solve_exposure_response(groups, std::log(2.05 / 2.0), ExposureResponseOptions{});
  EXPECT_FALSE(r.determined);
  EXPECT_NE(r.why.find("exposures differ"), std::string::npos) << r.why;
  EXPECT_LT(crf_l2(r.crf.table(), MonotoneCrf::gamma(2.2f).table()), 1e-9);  // the guess, unchanged
  ExposureResponse few = solve_exposure_response(synthetic_groups({1.5f, 5.0f}, 100, 0.0f, 5), std::log(5.0 / 1.5),
                                                 ExposureResponseOptions{});
  EXPECT_FALSE(few.determined);
  EXPECT_NE(few.why.find("usable readings"), std::string::npos) << few.why;
}

TEST(ExposureResponse, APowerLawStaysAPowerLaw) {
  // Readings through x^(1/2.6), six views' worth of exposures, two to five readings per point.
  Pcg32 rng(9, 2);
  std::vector<ExposureGroup> groups;
  for (int i = 0; i < 15000; ++i) {
    const float X = std::exp(-4.0f * rng.uniform()) / 6;
    ExposureGroup g;
    const int n = 2 + int(rng.uniform() * 4);
    for (int v = 0; v < n; ++v) {
      const float e = 1.5f + 4 * rng.uniform();
      g.pixels.push_back(Vec3f(std::round(std::pow(std::min(e * X, 1.0f), 1 / 2.6f) * 255) / 255));
      g.log_exposure.push_back(std::log(e));
    }
    groups.push_back(g);
  }
  ExposureResponse r = solve_exposure_response(groups, std::log(5.5 / 1.5), ExposureResponseOptions{});
  ASSERT_TRUE(r.determined) << r.why;
  EXPECT_LT(crf_l2(r.crf.table(), MonotoneCrf::gamma(2.6f).table()), 5e-5);
}
