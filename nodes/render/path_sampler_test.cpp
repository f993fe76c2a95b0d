// The path tracer's sample streams: the Owen scramble is a nested bijection, a pixel's Sobol
// samples are (0, m, 2)-nets in every dimension pair and stratified in every 1D dimension,
// every number is uniform over scrambles, and estimates are unbiased with less variance than
// independent numbers on a smooth integrand. The random stream keeps PCG32's sequence.
#include "render/path_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

namespace iif {
namespace {

TEST(OwenScramble, IsANestedBijectionOfTheSampleIndex) {
  // The first 2^m indices map onto one aligned block of 2^m values: a whole net of the sequence.
  for (uint32_t seed : {0u, 1u, 0xdeadbeefu, 12345u}) {
    for (int m : {0, 3, 6, 10}) {
      std::set<uint32_t> out;
      uint32_t block = 0;
      for (uint32_t i = 0; i < (1u << m); ++i) {
        const uint32_t s = sobol::owen_scramble(i, seed);
        if (i == 0) block = s >> m;
        EXPECT_EQ(s >> m, block) << "seed " << seed << " m " << m << " index " << i;
        out.insert(s);
      }
      EXPECT_EQ(out.size(), size_t(1) << m);
    }
  }
  // Digit k of a scrambled fraction depends only on the digits before it.
  for (uint32_t seed : {7u, 99u}) {
    const uint32_t a = 0xa5000000u, b = 0xa5ffffffu;  // the same first 8 digits
    EXPECT_EQ(sobol::owen_scramble(a, seed) >> 24, sobol::owen_scramble(b, seed) >> 24);
  }
}

// Counts points of one pair per elementary interval of area 1/n: 2^j x 2^(m-j) boxes.
void expect_net(const std::vector<Vec2f>& p, int m, const std::string& what) {
  const uint32_t n = 1u << m;
  for (int j = 0; j <= m; ++j) {
    const uint32_t nx = 1u << j, ny = n / nx;
    std::vector<int> count(n, 0);
    for (const Vec2f& q : p) ++count[uint32_t(q.y * float(ny)) * nx + uint32_t(q.x * float(nx))];
    for (uint32_t c = 0; c < n; ++c) ASSERT_EQ(count[c], 1) << what << ": box " << c << " of " << nx << "x" << ny;
  }
}

TEST(SobolStream, EveryDimensionPairOfAPixelIsANet) {
  for (int m : {4, 6}) {
    const uint32_t n = 1u << m;
    for (uint64_t pixel : {0ull, 1ull, 987654321ull}) {
      SobolStream s(pixel);
      // Sample i draws pair 0, a 1D, pair 2, pair 3, a 1D: record each pair and 1D dimension.
      std::vector<std::vector<Vec2f>> pairs(3);
      std::vector<std::vector<float>> ones(2);
      for (uint32_t i = 0; i < n; ++i) {
        s.start(i);
        pairs[0].push_back(s.next2d());
        ones[0].push_back(s.next1d());
        pairs[1].push_back(s.next2d());
        pairs[2].push_back(s.next2d());
        ones[1].push_back(s.next1d());
      }
      for (size_t d = 0; d < pairs.size(); ++d)
        expect_net(pairs[d], m, "pixel " + std::to_string(pixel) + " pair " + std::to_string(d));
      for (const auto& one : ones) {
        std::vector<int> count(n, 0);
        for (float u : one) ++count[uint32_t(u * float(n))];
        for (int c : count) EXPECT_EQ(c, 1);
      }
      // Padding: pairs are scrambled and ordered independently, so pair 1 is not pair 0 again.
      EXPECT_NE(pairs[0][1].x, pairs[1][1].x);
    }
  }
}

TEST(SobolStream, EveryNumberIsUniformOverScrambles) {
  // Sample 5, pair 1 and the 1D after it, over 20000 pixels: chi-square against 16 equal bins.
  const int pixels = 20000, bins = 16;
  std::vector<int> hx(bins, 0), hy(bins, 0), h1(bins, 0);
  for (int p = 0; p < pixels; ++p) {
    SobolStream s(uint64_t(p) * 7919u);
    s.start(5);
    s.next2d();
    const Vec2f q = s.next2d();
    const float u = s.next1d();
    ASSERT_TRUE(q.x >= 0 && q.x < 1 && q.y >= 0 && q.y < 1 && u >= 0 && u < 1);
    ++hx[int(q.x * bins)];
    ++hy[int(q.y * bins)];
    ++h1[int(u * bins)];
  }
  for (const auto* h : {&hx, &hy, &h1}) {
    double chi2 = 0, e = double(pixels) / bins;
    for (int c : *h) chi2 += (c - e) * (c - e) / e;
    EXPECT_LT(chi2, 37.7) << "15 degrees of freedom, p = 0.001";
  }
}

// One pixel's estimate of the integral of f over the unit square from n samples of pair 1.
template <class F>
double pixel_estimate(PathSampleStream& s, SobolStream* sobol, int n, F f) {
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    if (sobol) sobol->start(uint32_t(i));
    s.next2d();  // the sub-pixel position, as the tracer draws it
    const Vec2f q = s.next2d();
    sum += f(q.x, q.y);
  }
  return sum / n;
}

TEST(SobolStream, EstimatesAreUnbiasedAndLessNoisyThanIndependentNumbers) {
  // A smooth bump and a discontinuous one (a shadow edge); both integrals are known.
  auto smooth = [](double x, double y) { return std::exp(-4 * ((x - 0.3) * (x - 0.3) + (y - 0.6) * (y - 0.6))); };
  const double erf_part = [] {
    auto g = [](double a, double b) { return std::sqrt(M_PI) / 4 * (std::erf(2 * b) - std::erf(2 * a)); };
    return g(-0.3, 0.7) * g(-0.6, 0.4);
  }();
  auto edge = [](double x, double y) { return x + 0.5 * y < 0.6 ? 1.0 : 0.0; };
  // Area of {x + y/2 < 0.6} in the unit square: integral over y of clamp(0.6 - y/2, 0, 1) = 0.6 - 1/4.
  const double edge_true = 0.35;
  const int pixels = 2000, n = 64;
  for (int which = 0; which < 2; ++which) {
    const double truth = which == 0 ? erf_part : edge_true;
    double sobol_sum = 0, sobol_sq = 0, random_sq = 0;
    for (int p = 0; p < pixels; ++p) {
      SobolStream s{uint64_t(p)};
      Pcg32 rng{uint64_t(p), uint64_t(p)};
      RandomStream r(rng);
      const double es = which == 0 ? pixel_estimate(s, &s, n, smooth) : pixel_estimate(s, &s, n, edge);
      const double er = which == 0 ? pixel_estimate(r, nullptr, n, smooth) : pixel_estimate(r, nullptr, n, edge);
      sobol_sum += es - truth;
      sobol_sq += (es - truth) * (es - truth);
      random_sq += (er - truth) * (er - truth);
    }
    const double bias = sobol_sum / pixels, mse_sobol = sobol_sq / pixels, mse_random = random_sq / pixels;
    std::printf("%s: bias %.2e (stderr %.2e), MSE sobol %.3e vs random %.3e (ratio %.4f)\n",
                which == 0 ? "smooth" : "edge", bias, std::sqrt(mse_sobol / pixels), mse_sobol, mse_random,
                mse_sobol / mse_random);
    EXPECT_LT(std::abs(bias), 4 * std::sqrt(mse_sobol / pixels) + 1e-7);
    // Owen-scrambled nets: O(n^-3) variance for smooth integrands, O(n^-1.5) along an edge.
    EXPECT_LT(mse_sobol, (which == 0 ? 0.01 : 0.3) * mse_random);
  }
}

TEST(RandomStream, DrawsThePcg32SequenceInOrder) {
  Pcg32 a(11, 3), b(11, 3);
  RandomStream s(a);
  for (int i = 0; i < 10; ++i) {
    const float x = b.uniform(), y = b.uniform(), z = b.uniform();
    const Vec2f q = s.next2d();
    EXPECT_EQ(q.x, x);
    EXPECT_EQ(q.y, y);
    EXPECT_EQ(s.next1d(), z);
  }
}

}  // namespace
}  // namespace iif
