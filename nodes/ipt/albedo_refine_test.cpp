#include "ipt/albedo_refine.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/rng.h"

using namespace iif;
using namespace iif::ipt;

namespace {

// n observations of one cell whose true albedo is `truth`, input albedo `input`, rendered
// through crf (LDR) or as HDR radiance; K in [0.3, 0.9], S in [0, 0.05], exposures around 1.
std::vector<RefineObservation> cell_observations(uint64_t cell, size_t n, Vec3f truth, Vec3f input,
                                                 const MonotoneCrf& crf, bool ldr, Pcg32& rng, float noise = 0) {
  std::vector<RefineObservation> out;
  for (size_t i = 0; i < n; ++i) {
    RefineObservation ob;
    ob.cell = cell;
    ob.albedo = input;
    const float k = 0.3f + 0.6f * rng.uniform();
    ob.coef = Vec3f(k, 0.95f * k, 0.9f * k);
    ob.rest = Vec3f(0.05f * rng.uniform());
    ob.exposure = 0.8f + 0.4f * rng.uniform();
    for (int c = 0; c < 3; ++c) {
      const float L = truth[c] * ob.coef[c] + ob.rest[c];
      const float v = ldr ? crf.apply(c, std::clamp(ob.exposure * L, 0.0f, 1.0f)) : ob.exposure * L;
      ob.observed[c] = v + noise * rng.normal();
    }
    out.push_back(ob);
  }
  return out;
}

MonotoneCrf test_response() { return MonotoneCrf::gamma(2.2f); }

}  // namespace

// A textured object: every cell has its own albedo, the input is the object's mean (what a
// per-object affine fit can represent). With a weak prior the refinement recovers each cell's
// albedo through the LDR response.
TEST(AlbedoRefine, RecoversATextureThePerObjectFitCannotRepresent) {
  const MonotoneCrf crf = test_response();
  Pcg32 rng(7, 0);
  std::vector<RefineObservation> obs;
  std::vector<Vec3f> truth;
  const Vec3f mean(0.45f, 0.4f, 0.35f);
  for (uint64_t cell = 0; cell < 40; ++cell) {
    // A checker of two colours plus per-cell variation: far from one affine of a constant.
    const Vec3f t = (cell % 2 ? Vec3f(0.75f, 0.6f, 0.3f) : Vec3f(0.15f, 0.2f, 0.4f)) +
                    Vec3f(0.05f * rng.uniform(), 0.05f * rng.uniform(), 0.05f * rng.uniform());
    truth.push_back(t);
    auto o = cell_observations(cell, 12, t, mean, crf, true, rng);
    obs.insert(obs.end(), o.begin(), o.end());
  }
  RefineOptions o;
  o.lambda = 1e-6;
  o.iterations = 20;
  RefineResult r = refine_cells(obs, crf, o);
  ASSERT_EQ(r.cells_refined, 40u);
  ASSERT_EQ(r.cells.size(), 40u);
  for (size_t k = 0; k < 40; ++k) {
    EXPECT_EQ(r.cells[k], k);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c] + r.delta[k][c], truth[k][c], 2e-3) << "cell " << k << " channel " << c;
  }
  EXPECT_LT(r.loss_after, 1e-3 * r.loss_before);
}

// The prior counts as lambda observations: with the HDR model (linear) the correction is the
// least-squares one shrunk by sum J^2 / (sum J^2 + lambda mean J^2) = n / (n + lambda).
TEST(AlbedoRefine, HdrIsTheClosedFormShrunkByThePrior) {
  const MonotoneCrf crf;
  Pcg32 rng(3, 0);
  const Vec3f input(0.5f), truth(0.7f, 0.3f, 0.55f);
  auto obs = cell_observations(0, 10, truth, input, crf, false, rng);
  RefineOptions o;
  o.ldr = false;
  o.lambda = 5;
  o.iterations = 1;  // one Gauss-Newton step is exact for the linear model
  for (int c = 0; c < 3; ++c) {
    double jr = 0, jj = 0;
    for (const auto& ob : obs) {
      const double J = double(ob.exposure) * ob.coef[c];
      jr += J * (ob.observed[c] - ob.exposure * (input[c] * ob.coef[c] + ob.rest[c]));
      jj += J * J;
    }
    const double w = refine_prior_weight(obs.data(), obs.size(), c, crf, o);
    EXPECT_NEAR(w, o.lambda * jj / 10.0, 1e-9 * w);
    const double closed = jr / (jj + w);
    EXPECT_NEAR(refine_channel(obs.data(), obs.size(), c, w, crf, o), closed, 1e-6);
    EXPECT_NEAR(closed, (truth[c] - input[c]) * 10.0 / 15.0, 1e-5);  // noise-free data: (n / (n + lambda)) x the truth
  }
}

TEST(AlbedoRefine, HugeLambdaKeepsTheInputExactly) {
  const MonotoneCrf crf = test_response();
  Pcg32 rng(11, 0);
  std::vector<RefineObservation> obs;
  for (uint64_t cell = 0; cell < 5; ++cell) {
    auto o = cell_observations(cell, 20, Vec3f(0.9f, 0.1f, 0.6f), Vec3f(0.4f), crf, true, rng);
    obs.insert(obs.end(), o.begin(), o.end());
  }
  RefineOptions o;
  o.lambda = 1e30;
  RefineResult r = refine_cells(obs, crf, o);
  EXPECT_EQ(r.cells_refined, 5u);
  EXPECT_TRUE(r.cells.empty());  // every correction is exactly 0: nothing stored
  EXPECT_EQ(r.loss_after, r.loss_before);
}

TEST(AlbedoRefine, CellsWithTooFewObservationsKeepTheInput) {
  const MonotoneCrf crf = test_response();
  Pcg32 rng(5, 0);
  auto few = cell_observations(1, 3, Vec3f(0.9f), Vec3f(0.3f), crf, true, rng);
  auto many = cell_observations(2, 4, Vec3f(0.9f), Vec3f(0.3f), crf, true, rng);
  // Saturated pixels carry no gradient and do not count: 3 informative + 5 clamped.
  auto clamped = cell_observations(3, 8, Vec3f(0.9f), Vec3f(0.3f), crf, true, rng);
  for (size_t i = 0; i < 5; ++i) clamped[i].observed = Vec3f(1.0f), clamped[i].rest = Vec3f(5.0f);
  std::vector<RefineObservation> obs = few;
  obs.insert(obs.end(), many.begin(), many.end());
  obs.insert(obs.end(), clamped.begin(), clamped.end());
  RefineOptions o;
  o.min_observations = 4;
  RefineResult r = refine_cells(obs, crf, o);
  EXPECT_EQ(r.cells_seen, 3u);
  EXPECT_EQ(r.cells_kept, 2u);
  EXPECT_EQ(r.cells_refined, 1u);
  ASSERT_EQ(r.cells.size(), 1u);
  EXPECT_EQ(r.cells[0], 2u);
  EXPECT_GT(r.delta[0].x, 0.15f);  // 4 observations against the prior of 4: about half of 0.9 - 0.3
}

TEST(AlbedoRefine, GradientMatchesFiniteDifferences) {
  const MonotoneCrf crf = MonotoneCrf::gamma(1.8f, 16);
  Pcg32 rng(9, 0);
  auto obs = cell_observations(0, 25, Vec3f(0.6f, 0.5f, 0.2f), Vec3f(0.35f, 0.45f, 0.3f), crf, true, rng, 0.01f);
  RefineOptions o;
  for (int c = 0; c < 3; ++c) {
    const double w = refine_prior_weight(obs.data(), obs.size(), c, crf, o);
    for (double d : {-0.2, -0.031, 0.017, 0.13, 0.3}) {
      double g;
      refine_objective(obs.data(), obs.size(), c, d, w, crf, o, &g);
      const double h = 1e-6;
      const double fp = refine_objective(obs.data(), obs.size(), c, d + h, w, crf, o);
      const double fm = refine_objective(obs.data(), obs.size(), c, d - h, w, crf, o);
      // Piecewise-linear response: a step across a knot changes the slope; h is far below the pieces.
      EXPECT_NEAR(g, (fp - fm) / (2 * h), 1e-4 * std::max(1.0, std::abs(g))) << "channel " << c << " d " << d;
    }
  }
}

// Through the nonlinear response, with noise and clamped pixels: the Gauss-Newton result is the
// minimiser a brute-force scan over d finds.
TEST(AlbedoRefine, GaussNewtonFindsTheBruteForceMinimum) {
  const MonotoneCrf crf = MonotoneCrf::gamma(2.4f, 32);
  Pcg32 rng(21, 0);
  auto obs = cell_observations(0, 30, Vec3f(0.85f, 0.25f, 0.6f), Vec3f(0.4f), crf, true, rng, 0.02f);
  for (size_t i = 0; i < 4; ++i) obs[i].observed = Vec3f(0.95f);  // saturated, as next to a light
  RefineOptions o;
  o.lambda = 2;
  o.iterations = 30;
  for (int c = 0; c < 3; ++c) {
    const double w = refine_prior_weight(obs.data(), obs.size(), c, crf, o);
    const double d = refine_channel(obs.data(), obs.size(), c, w, crf, o);
    const double f = refine_objective(obs.data(), obs.size(), c, d, w, crf, o);
    double best = 1e300, best_d = 0;
    for (int k = -20000; k <= 20000; ++k) {
      const double dd = k * 5e-5;
      const double fd = refine_objective(obs.data(), obs.size(), c, dd, w, crf, o);
      if (fd < best) best = fd, best_d = dd;
    }
    EXPECT_LE(f, best + 1e-7) << "channel " << c;
    EXPECT_NEAR(d, best_d, 1e-3) << "channel " << c;
  }
}

TEST(AlbedoRefine, RejectsUnsortedObservations) {
  std::vector<RefineObservation> obs(2);
  obs[0].cell = 5;
  obs[1].cell = 4;
  EXPECT_THROW(refine_cells(obs, MonotoneCrf(), RefineOptions{}), std::invalid_argument);
}
