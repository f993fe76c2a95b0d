// Finite-difference and analytic checks of every per-ray backward pass in laplace.h.
#include "learn/laplace.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "core/rng.h"

namespace iif {
namespace {

// Central difference of f at x[i] (x is modified and restored).
double fd(std::vector<float>& x, size_t i, const std::function<double()>& f, float h = 1e-3f) {
  const float x0 = x[i];
  x[i] = x0 + h;
  const double fp = f();
  x[i] = x0 - h;
  const double fm = f();
  x[i] = x0;
  return (fp - fm) / (2.0 * h);
}

void expect_close(double analytic, double numeric, double tol, const std::string& what) {
  EXPECT_NEAR(analytic, numeric, tol * (1.0 + std::fabs(numeric))) << what;
}

TEST(LaplaceKl, MatchesClosedFormAndIsZeroAtEquality) {
  EXPECT_NEAR(laplace_kl(0.3f, 0.1f, 0.3f, 0.1f), 0.0f, 1e-7f);
  // Direct formula in double.
  const double mp = 0.2, bp = 0.05, mq = 0.6, bq = 0.2, d = std::fabs(mp - mq);
  const double direct = std::log(bq / bp) + d / bq + (bp / bq) * std::exp(-d / bp) - 1.0;
  EXPECT_NEAR(laplace_kl(0.2f, 0.05f, 0.6f, 0.2f), direct, 1e-5);
  // Tiny differences: the cancellation-free form stays accurate (relative), never negative.
  const float tiny = laplace_kl(0.5f, 0.1f, 0.5f + 1e-6f, 0.1f * (1 + 1e-6f));
  EXPECT_GE(tiny, 0.0f);
  EXPECT_LT(tiny, 1e-9f);
}

TEST(LaplaceKl, GradientMatchesFiniteDifferences) {
  Pcg32 rng(1, 2);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<float> x = {rng.uniform(), 0.01f + 0.5f * rng.uniform(), rng.uniform(), 0.01f + 0.5f * rng.uniform()};
    if (std::fabs(x[0] - x[2]) < 0.01f) continue;  // |Δ| kink
    float g[4];
    laplace_kl(x[0], x[1], x[2], x[3], g);
    auto f = [&] { return double(laplace_kl(x[0], x[1], x[2], x[3])); };
    for (size_t i = 0; i < 4; ++i) expect_close(g[i], fd(x, i, f, 1e-4f), 2e-2, "kl arg " + std::to_string(i));
  }
}

TEST(LaplaceKl, MuGradientIsBoundedAsMethodSays) {
  // dKL/dmu_q = sign(Δ)(1 − e^{−Δ/b_ref}) / b_pred: bounded by 1/b_pred for outliers.
  float g[4];
  laplace_kl(0.0f, 0.05f, 1.0f, 0.1f, g);
  EXPECT_NEAR(g[2], (1.0f - std::exp(-1.0f / 0.05f)) / 0.1f, 1e-4f);
  EXPECT_LE(std::fabs(g[2]), 1.0f / 0.1f + 1e-5f);
}

struct RayFixture {
  int K = 5;
  std::vector<float> cand, albedo, rough, metal, logits;
  explicit RayFixture(int k, uint64_t seed) : K(k) {
    Pcg32 rng(seed, 7);
    for (int i = 0; i < K * kChannels; ++i) cand.push_back(0.1f + 0.8f * rng.uniform());
    for (int kk = 0; kk < K; ++kk) {
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 4; ++j) albedo.push_back((i == j ? 0.9f : 0.0f) + 0.1f * (rng.uniform() - 0.5f));
      rough.push_back(0.8f + 0.3f * rng.uniform());
      rough.push_back(0.1f * (rng.uniform() - 0.5f));
      metal.push_back(0.8f + 0.3f * rng.uniform());
      metal.push_back(0.1f * (rng.uniform() - 0.5f));
      for (int g = 0; g < 3; ++g) logits.push_back(rng.uniform() - 0.5f);
    }
  }
};

// A scalar function of the reference distribution exercising every output: Σ a_c μ_c + c_c b_c.
double reference_objective(const RayFixture& r, float tau, const float* a, const float* c) {
  std::vector<float> xbar(r.K * kChannels), w(r.K * kGroups);
  std::vector<uint8_t> pass(r.K * kChannels);
  transform_candidates(r.cand.data(), r.K, r.albedo.data(), r.rough.data(), r.metal.data(), xbar.data(), pass.data());
  ReferenceLaplace ref;
  reference_forward(xbar.data(), r.logits.data(), r.K, tau, w.data(), ref);
  double v = 0;
  for (int ch = 0; ch < kChannels; ++ch) v += a[ch] * ref.mu[ch] + c[ch] * ref.b[ch];
  return v;
}

TEST(ReferenceMixture, GradientWrtTransformsAndLogitsMatchesFiniteDifferences) {
  const float a[5] = {0.7f, -0.3f, 1.1f, 0.5f, -0.9f}, c[5] = {1.3f, 0.4f, -0.8f, 0.6f, 1.0f};
  for (int K : {1, 2, 5, 8}) {
    for (float tau : {1.0f, 0.3f}) {
      RayFixture r(K, 10 + K);
      std::vector<float> xbar(K * kChannels), w(K * kGroups), dxbar(K * kChannels, 0.0f), dlog(K * kGroups, 0.0f);
      std::vector<uint8_t> pass(K * kChannels);
      transform_candidates(r.cand.data(), K, r.albedo.data(), r.rough.data(), r.metal.data(), xbar.data(), pass.data());
      ReferenceLaplace ref;
      reference_forward(xbar.data(), r.logits.data(), K, tau, w.data(), ref);
      reference_backward(xbar.data(), w.data(), K, tau, ref, a, c, dxbar.data(), dlog.data());
      std::vector<float> dA(K * 12, 0.0f), dr(K * 2, 0.0f), dm(K * 2, 0.0f);
      transform_candidates_backward(r.cand.data(), K, pass.data(), dxbar.data(), dA.data(), dr.data(), dm.data());
      auto f = [&] { return reference_objective(r, tau, a, c); };
      // h small enough not to reorder the median's deviations
      for (size_t i = 0; i < r.albedo.size(); ++i) expect_close(dA[i], fd(r.albedo, i, f, 2e-4f), 2e-2, "A");
      for (size_t i = 0; i < r.rough.size(); ++i) expect_close(dr[i], fd(r.rough, i, f, 2e-4f), 2e-2, "rough");
      for (size_t i = 0; i < r.metal.size(); ++i) expect_close(dm[i], fd(r.metal, i, f, 2e-4f), 2e-2, "metal");
      for (size_t i = 0; i < r.logits.size(); ++i) expect_close(dlog[i], fd(r.logits, i, f, 2e-4f), 2e-2, "z");
    }
  }
}

TEST(ReferenceMixture, MedianIsLowerMiddleAndFloored) {
  // K = 4 equal weights, values 0, 0.1, 0.2, 0.7 in every channel: μ = 0.25, deviations
  // 0.25, 0.15, 0.05, 0.45 -> sorted 0.05, 0.15, 0.25, 0.45 -> lower middle 0.15 (candidate 1).
  const int K = 4;
  const float vals[4] = {0.0f, 0.1f, 0.2f, 0.7f};
  std::vector<float> xbar(K * kChannels), logits(K * kGroups, 0.0f), w(K * kGroups);
  for (int k = 0; k < K; ++k)
    for (int c = 0; c < kChannels; ++c) xbar[k * kChannels + c] = vals[k];
  ReferenceLaplace ref;
  reference_forward(xbar.data(), logits.data(), K, 1.0f, w.data(), ref);
  for (int c = 0; c < kChannels; ++c) {
    EXPECT_NEAR(ref.mu[c], 0.25f, 1e-6f);
    EXPECT_NEAR(ref.b[c], 0.15f, 1e-6f);
    EXPECT_EQ(ref.median_k[c], 1);
    EXPECT_FALSE(ref.floored[c]);
  }
  // Identical candidates: zero spread -> floor 0.01, no gradient through b.
  std::fill(xbar.begin(), xbar.end(), 0.4f);
  reference_forward(xbar.data(), logits.data(), K, 1.0f, w.data(), ref);
  for (int c = 0; c < kChannels; ++c) {
    EXPECT_FLOAT_EQ(ref.b[c], kScaleFloor);
    EXPECT_TRUE(ref.floored[c]);
  }
}

TEST(Softmax, TemperatureAnnealedTo1e6StaysFinite) {
  const float z[4] = {0.3f, -2.0f, 0.31f, 100.0f};
  float w[4];
  softmax_tempered(z, 1, 4, 1.0f / 1e-6f, w, 1);
  for (float v : w) EXPECT_TRUE(std::isfinite(v));
  EXPECT_FLOAT_EQ(w[3], 1.0f);
  const float zn[3] = {-1e30f, -std::numeric_limits<float>::infinity(), 0.0f};
  softmax_tempered(zn, 1, 3, 1e6f, w, 1);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(std::isfinite(w[k]));
}

TEST(LabelLoss, GradientMatchesFiniteDifferencesAndSoftLabelsAreStopGradient) {
  for (int K : {1, 3, 6}) {
    for (float tau : {1.0f, 0.2f}) {
      RayFixture r(K, 50 + K);
      std::vector<float> xbar(K * kChannels), dlog(K * kGroups, 0.0f);
      std::vector<uint8_t> pass(K * kChannels);
      transform_candidates(r.cand.data(), K, r.albedo.data(), r.rough.data(), r.metal.data(), xbar.data(), pass.data());
      const float mu[5] = {0.3f, 0.5f, 0.7f, 0.4f, 0.2f};
      label_loss(mu, xbar.data(), r.logits.data(), K, tau, 0.5f, 1.0f, dlog.data());
      auto f = [&] { return double(label_loss(mu, xbar.data(), r.logits.data(), K, tau, 0.5f, 0.0f, nullptr)); };
      for (size_t i = 0; i < r.logits.size(); ++i) expect_close(dlog[i], fd(r.logits, i, f), 1e-2, "label z");
      // Σ_k dz_k = 0 per group (softmax shift invariance), and K = 1 gives zero loss.
      for (int g = 0; g < 3; ++g) {
        double s = 0;
        for (int k = 0; k < K; ++k) s += dlog[k * 3 + g];
        EXPECT_NEAR(s, 0.0, 1e-5);
      }
      if (K == 1) {
        EXPECT_NEAR(f(), 0.0, 1e-6);
      }
      // Reusing reference_forward()'s softmax gives the same loss and gradient.
      std::vector<float> w(K * kGroups), dlog2(K * kGroups, 0.0f);
      ReferenceLaplace ref;
      reference_forward(xbar.data(), r.logits.data(), K, tau, w.data(), ref);
      const float l2 = label_loss(mu, xbar.data(), r.logits.data(), K, tau, 0.5f, 1.0f, dlog2.data(), &ref, w.data());
      EXPECT_NEAR(l2, f(), 1e-5);
      for (size_t i = 0; i < dlog.size(); ++i) EXPECT_NEAR(dlog2[i], dlog[i], 1e-5);
    }
  }
}

TEST(TemperatureFloor, BackwardAndLabelLossUseTheForwardPassFloor) {
  // Below kMinTemperature every pass behaves as at the floor, so the label loss can reuse the
  // forward pass's log-sum-exp and the backward's 1/τ is the one the weights were made with.
  const int K = 4;
  RayFixture r(K, 77);
  std::vector<float> xbar(K * kChannels);
  std::vector<uint8_t> pass(K * kChannels);
  transform_candidates(r.cand.data(), K, r.albedo.data(), r.rough.data(), r.metal.data(), xbar.data(), pass.data());
  // Albedo logits with a near-tie of candidates 1 and 2: their weights are not one-hot at 1e-6.
  const float za[K] = {0.1f, 0.5f, 0.5f + 5e-7f, -0.2f};
  for (int k = 0; k < K; ++k) r.logits[k * kGroups + 0] = za[k];
  const float a[5] = {0.7f, -0.3f, 1.1f, 0.5f, -0.9f}, c[5] = {1.3f, 0.4f, -0.8f, 0.6f, 1.0f};
  const float mu[5] = {0.3f, 0.5f, 0.7f, 0.4f, 0.2f};
  struct Out {
    std::vector<float> w, dx, dz, dz_label;
    float loss, loss_reused;
  };
  auto run = [&](float tau) {
    Out o{std::vector<float>(K * kGroups), std::vector<float>(K * kChannels, 0.0f), std::vector<float>(K * kGroups, 0.0f),
          std::vector<float>(K * kGroups, 0.0f), 0.0f, 0.0f};
    ReferenceLaplace ref;
    reference_forward(xbar.data(), r.logits.data(), K, tau, o.w.data(), ref);
    reference_backward(xbar.data(), o.w.data(), K, tau, ref, a, c, o.dx.data(), o.dz.data());
    o.loss = label_loss(mu, xbar.data(), r.logits.data(), K, tau, tau, 1.0f, o.dz_label.data());
    o.loss_reused = label_loss(mu, xbar.data(), r.logits.data(), K, tau, tau, 0.0f, nullptr, &ref, o.w.data());
    return o;
  };
  const Out at_floor = run(kMinTemperature);
  for (float tau : {1e-9f, 0.0f}) {
    const Out o = run(tau);
    EXPECT_TRUE(std::isfinite(o.loss)) << tau;
    EXPECT_EQ(o.loss, at_floor.loss) << tau;
    EXPECT_EQ(o.loss_reused, o.loss) << tau;
    EXPECT_EQ(o.w, at_floor.w) << tau;
    EXPECT_EQ(o.dx, at_floor.dx) << tau;
    EXPECT_EQ(o.dz, at_floor.dz) << tau;
    EXPECT_EQ(o.dz_label, at_floor.dz_label) << tau;
  }
  // The near-tie really is soft at the floor (else the test would not see 1/τ at all).
  EXPECT_GT(at_floor.w[1 * kGroups + 0], 0.1f);
  EXPECT_GT(at_floor.w[2 * kGroups + 0], 0.1f);
}

TEST(LabelLoss, AnalyticTwoCandidateValue) {
  // One group in isolation: K = 2, logits 0 -> log w = log 0.5; q ∝ exp(−e/τ).
  const int K = 2;
  std::vector<float> xbar = {0.2f, 0.2f, 0.2f, 0.2f, 0.2f, 0.6f, 0.6f, 0.6f, 0.6f, 0.6f};
  std::vector<float> logits(6, 0.0f);
  const float mu[5] = {0.3f, 0.3f, 0.3f, 0.3f, 0.3f};
  // Each group: CE = −(q1 + q2) log 0.5 = log 2 regardless of q.
  EXPECT_NEAR(label_loss(mu, xbar.data(), logits.data(), K, 1.0f, 1.0f, 0.0f, nullptr), 3.0 * std::log(2.0), 1e-5);
}

TEST(IdentityRegularizer, ZeroAtIdentityAndGradientMatchesFiniteDifferences) {
  std::vector<float> A = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0}, r = {1, 0}, m = {1, 0};
  EXPECT_FLOAT_EQ(identity_regularizer(A.data(), r.data(), m.data(), 0, nullptr, nullptr, nullptr), 0.0f);
  Pcg32 rng(3, 3);
  for (float& v : A) v += 0.3f * (rng.uniform() - 0.5f);
  for (float& v : r) v += 0.3f * (rng.uniform() - 0.5f);
  for (float& v : m) v += 0.3f * (rng.uniform() - 0.5f);
  std::vector<float> dA(12, 0.0f), dr(2, 0.0f), dm(2, 0.0f);
  identity_regularizer(A.data(), r.data(), m.data(), 2.0f, dA.data(), dr.data(), dm.data());
  auto f = [&] { return 2.0 * identity_regularizer(A.data(), r.data(), m.data(), 0, nullptr, nullptr, nullptr); };
  for (size_t i = 0; i < 12; ++i) expect_close(dA[i], fd(A, i, f), 1e-2, "reg A");
  for (size_t i = 0; i < 2; ++i) expect_close(dr[i], fd(r, i, f), 1e-2, "reg r");
  for (size_t i = 0; i < 2; ++i) expect_close(dm[i], fd(m, i, f), 1e-2, "reg m");
  // Analytic value: scale-only A = 2I: ‖I‖² + ‖3I‖² = 3 + 27 = 30.
  std::vector<float> S = {2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0}, one = {1, 0};
  EXPECT_NEAR(identity_regularizer(S.data(), one.data(), one.data(), 0, nullptr, nullptr, nullptr), 30.0f, 1e-5f);
}

TEST(PredictHeads, RangesAndGradients) {
  std::vector<float> raw = {0.3f, -1.0f, 2.0f, -0.5f, 0.1f, -9.0f, 0.7f, -0.2f, 1.5f, 0.0f};
  PredictedLaplace p;
  predict_heads(raw.data(), p);
  EXPECT_GE(p.mu[3], kRoughnessMin);
  EXPECT_FLOAT_EQ(p.b[2], kScaleFloor);  // sigmoid(−9) < 0.01 -> floored
  const float dmu[5] = {0.5f, -1.0f, 0.3f, 0.8f, -0.4f}, db[5] = {0.2f, 0.9f, -0.6f, 1.1f, 0.7f};
  float draw[10];
  predict_heads_backward(raw.data(), dmu, db, draw);
  auto f = [&] {
    PredictedLaplace q;
    predict_heads(raw.data(), q);
    double v = 0;
    for (int c = 0; c < 5; ++c) v += dmu[c] * q.mu[c] + db[c] * q.b[c];
    return v;
  };
  for (size_t i = 0; i < 10; ++i) {
    if (i == 5) continue;  // floored head: straight-through by design, FD sees 0
    expect_close(draw[i], fd(raw, i, f), 1e-2, "head " + std::to_string(i));
  }
  EXPECT_GT(std::fabs(draw[5]), 0.0f);  // straight-through keeps the head alive
}

TEST(Candidates, ClampsAtZeroAndOneBlockGradientAndSanitiseCounts) {
  const int K = 2;
  std::vector<float> cand = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1};
  std::vector<float> A = {1.5f, 0, 0, 0.1f, 0, 1, 0, 0, 0, 0, 1, -0.2f};
  A.insert(A.end(), A.begin(), A.end());
  std::vector<float> r = {1, 0, 1, 0}, m = {1, 0, 1, 0}, xbar(10);
  std::vector<uint8_t> pass(10);
  transform_candidates(cand.data(), K, A.data(), r.data(), m.data(), xbar.data(), pass.data());
  for (int c = 0; c < 5; ++c) {
    EXPECT_GE(xbar[c], c == 3 ? kRoughnessMin : 0.0f);
    EXPECT_LE(xbar[5 + c], 1.0f);
  }
  EXPECT_FLOAT_EQ(xbar[3], kRoughnessMin);  // roughness 0 clamps to 0.02
  EXPECT_EQ(pass[3], 0);
  EXPECT_FLOAT_EQ(xbar[5], 1.0f);  // 1.5 + 0.1 clamps to 1
  EXPECT_EQ(pass[5], 0);
  std::vector<float> bad = {std::nanf(""), INFINITY, -INFINITY, 0.5f, 2.0f};
  EXPECT_EQ(sanitize_unit(bad.data(), bad.size()), 3u);
  EXPECT_EQ(bad, (std::vector<float>{0, 1, 0, 0.5f, 1}));
}

}  // namespace
}  // namespace iif
