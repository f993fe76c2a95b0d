// Closed-form consensus initialisation: the ridge solver against a direct solve, and on a
// synthetic multi-view scene with per-(view, candidate) colour errors and an outlier it must
// bring the candidates of all views much closer to the true albedo than identity does.
#include "fusion/alignment_init.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"
#include "fusion/laplace.h"

namespace iif {
namespace {

TEST(AlignmentInit, SolveRidgeMatchesNormalEquations) {
  // M = [[4,1],[1,3]], b = [1,2], λ = 0.5, w0 = [1, 0]: (M + λI) w = b + λ w0 -> solve by hand.
  const double M[4] = {4, 1, 1, 3}, b[2] = {1, 2}, w0[2] = {1, 0};
  double w[2];
  ASSERT_TRUE(solve_ridge(2, M, b, 0.5, w0, w));
  // [[4.5,1],[1,3.5]] w = [1.5, 2]: det = 14.75
  EXPECT_NEAR(w[0], (1.5 * 3.5 - 1 * 2) / 14.75, 1e-12);
  EXPECT_NEAR(w[1], (4.5 * 2 - 1 * 1.5) / 14.75, 1e-12);
  const double bad[4] = {0, 0, 0, 0};
  EXPECT_FALSE(solve_ridge(2, bad, b, 0.0, w0, w));
  EXPECT_EQ(w[0], 1.0);
}

TEST(AlignmentInit, ConsensusUndoesPerCandidateColourErrors) {
  const int V = 4, W = 16, H = 12, K = 5;
  Candidates c;
  c.K = K;
  Segments s;
  Pcg32 rng(1, 2);
  std::vector<std::vector<Vec3f>> truth(V);
  for (int v = 0; v < V; ++v) {
    c.views.push_back({W, H, std::vector<uint8_t>(size_t(K) * W * H * 5)});
    std::vector<int32_t> ps(size_t(W) * H);
    // object 0 left half, object 1 right half; segments view-major
    s.segments.push_back({v, 0, int64_t(W / 2) * H});
    s.segments.push_back({v, 1, int64_t(W / 2) * H});
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) ps[size_t(y) * W + x] = 2 * v + (x < W / 2 ? 0 : 1);
    s.pixel_segment.push_back(ps);
    truth[v].resize(size_t(W) * H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {  // texture that is a function of the pixel (same across views)
        const float t = 0.5f + 0.25f * std::sin(0.7f * x + 0.3f * y);
        truth[v][size_t(y) * W + x] = x < W / 2 ? Vec3f(0.6f * t, 0.4f * t, 0.3f * t) : Vec3f(0.2f, 0.5f * t, 0.7f * t);
      }
    for (int k = 0; k < K; ++k) {
      // per-(view, candidate) multiplicative colour error, candidate 0 of view 0 a wild outlier
      Vec3f g(0.7f + 0.6f * rng.uniform(), 0.7f + 0.6f * rng.uniform(), 0.7f + 0.6f * rng.uniform());
      if (v == 0 && k == 0) g = Vec3f(0.2f, 1.6f, 0.3f);
      for (int p = 0; p < W * H; ++p) {
        uint8_t* px = &c.views[v].data[(size_t(k) * W * H + p) * 5];
        const Vec3f a = truth[v][p] * g;
        for (int ch = 0; ch < 3; ++ch) px[ch] = uint8_t(std::lround(std::clamp(a[ch], 0.0f, 1.0f) * 255));
        px[3] = uint8_t(128 + (k - 2) * 20), px[4] = 0;
      }
    }
  }
  // Cross-view spread: the texture is the same function of the pixel in every view, so after a
  // good alignment every (view, candidate) agrees at a pixel up to one common per-object colour
  // (which no alignment can know). Measure mean |x − mean over (view, candidate)|.
  auto spread_of = [&](const Alignment& a) {
    double e = 0;
    std::vector<float> x(size_t(V) * K * 5);
    for (int p = 0; p < W * H; ++p) {
      for (int v = 0; v < V; ++v) transformed_candidates(c, a, v, p % W, p / W, s.pixel_segment[v][p], &x[v * K * 5]);
      for (int ch = 0; ch < 3; ++ch) {
        double mean = 0;
        for (int i = 0; i < V * K; ++i) mean += x[i * 5 + ch] / (V * K);
        for (int i = 0; i < V * K; ++i) e += std::fabs(x[i * 5 + ch] - mean);
      }
    }
    return e / (V * W * H * K * 3);
  };
  const double e_identity = spread_of(Alignment::identity(int(s.size()), K));
  const Alignment init = consensus_alignment(c, s, 0.01);
  const double e_consensus = spread_of(init);
  EXPECT_GT(e_identity, 0.04);
  EXPECT_LT(e_consensus, 0.2 * e_identity) << e_identity << " -> " << e_consensus;
  // roughness candidates differ by constant offsets: aligned to the common median (0.5)
  float x[K * 5];
  transformed_candidates(c, init, 1, 3, 3, s.pixel_segment[1][3 * W + 3], x);
  for (int k = 0; k < K; ++k) EXPECT_NEAR(x[k * 5 + 3], 128 / 255.0f, 0.03f);
}

TEST(AlignmentInit, FlatSegmentStaysNearIdentityAndFinite) {
  // A one-pixel, constant segment: the ridge keeps the system solvable.
  Candidates c;
  c.K = 1;
  c.views.push_back({1, 1, {100, 100, 100, 50, 0}});
  Segments s;
  s.segments = {{0, 0, 1}};
  s.pixel_segment = {{0}};
  Alignment a = consensus_alignment(c, s, 0.01);
  for (float v : a.albedo) EXPECT_TRUE(std::isfinite(v));
  EXPECT_NEAR(a.albedo_at(0, 0)[0], 1.0f, 0.05f);
}

}  // namespace
}  // namespace iif
