#include "ipt/nnls.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"

using namespace iif;
using namespace iif::ipt;

namespace {
double objective(const std::vector<double>& A, const std::vector<double>& b, const std::vector<double>& x, int n) {
  double f = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) f += 0.5 * x[i] * A[i * n + j] * x[j];
    f -= b[i] * x[i];
  }
  return f;
}
}  // namespace

// Independent reference: enumerate every active set, solve the unconstrained system on it
// (Gaussian elimination), keep the feasible solution with the lowest objective.
TEST(Nnls, MatchesActiveSetEnumeration) {
  Pcg32 rng(11, 0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 4, m = 12;
    std::vector<double> M(m * n), y(m);
    for (auto& v : M) v = rng.uniform();
    for (auto& v : y) v = rng.uniform() * 2 - 0.7;
    std::vector<double> A(n * n, 0), b(n, 0);
    for (int r = 0; r < m; ++r)
      for (int i = 0; i < n; ++i) {
        b[i] += M[r * n + i] * y[r];
        for (int j = 0; j < n; ++j) A[i * n + j] += M[r * n + i] * M[r * n + j];
      }
    double best = 1e300;
    for (int mask = 0; mask < (1 << n); ++mask) {
      std::vector<int> idx;
      for (int i = 0; i < n; ++i)
        if (mask >> i & 1) idx.push_back(i);
      int k = int(idx.size());
      std::vector<double> S(k * (k + 1));
      for (int a = 0; a < k; ++a) {
        for (int c = 0; c < k; ++c) S[a * (k + 1) + c] = A[idx[a] * n + idx[c]];
        S[a * (k + 1) + k] = b[idx[a]];
      }
      for (int p = 0; p < k; ++p)
        for (int r = p + 1; r < k; ++r) {
          double f = S[r * (k + 1) + p] / S[p * (k + 1) + p];
          for (int c = p; c <= k; ++c) S[r * (k + 1) + c] -= f * S[p * (k + 1) + c];
        }
      std::vector<double> z(k);
      for (int p = k - 1; p >= 0; --p) {
        double s = S[p * (k + 1) + k];
        for (int c = p + 1; c < k; ++c) s -= S[p * (k + 1) + c] * z[c];
        z[p] = s / S[p * (k + 1) + p];
      }
      std::vector<double> x(n, 0);
      bool ok = true;
      for (int a = 0; a < k; ++a) {
        if (z[a] < -1e-12) ok = false;
        x[idx[a]] = z[a];
      }
      if (ok) best = std::min(best, objective(A, b, x, n));
    }
    NnlsResult r = nnls_normal_equations(A, b, n, 100000, 1e-14);
    for (double v : r.x) EXPECT_GE(v, 0.0);
    EXPECT_NEAR(objective(A, b, r.x, n), best, 1e-8 * std::max(1.0, std::abs(best)));
  }
}

TEST(Nnls, ZeroColumnGetsZero) {
  std::vector<double> A{2, 0, 0, 0}, b{4, 3};
  NnlsResult r = nnls_normal_equations(A, b, 2);
  EXPECT_NEAR(r.x[0], 2.0, 1e-12);
  EXPECT_EQ(r.x[1], 0.0);
}

// The bounds: a sweep cap or a time cap ends the solve early, says so, and leaves a feasible
// iterate no worse than x = 0; without them the same problem converges.
TEST(Nnls, SweepAndTimeCapsEndEarlyAndSaySo) {
  Pcg32 rng(3, 0);
  const int n = 60, m = 80;
  std::vector<double> M(m * n), A(n * n, 0), b(n, 0);
  for (auto& v : M) v = rng.uniform();  // strongly correlated columns: Gauss-Seidel converges slowly
  for (int r = 0; r < m; ++r)
    for (int i = 0; i < n; ++i) {
      b[i] += M[r * n + i];
      for (int j = 0; j < n; ++j) A[i * n + j] += M[r * n + i] * M[r * n + j];
    }
  NnlsResult capped = nnls_normal_equations(A, b, n, 2, 1e-12);
  EXPECT_FALSE(capped.converged);
  EXPECT_FALSE(capped.timed_out);
  EXPECT_EQ(capped.sweeps, 2);
  for (double v : capped.x) EXPECT_GE(v, 0.0);
  EXPECT_LT(objective(A, b, capped.x, n), 0.0);
  NnlsResult timed = nnls_normal_equations(A, b, n, 1000000, 1e-12, 1e-9);
  EXPECT_TRUE(timed.timed_out);
  EXPECT_FALSE(timed.converged);
  EXPECT_EQ(timed.sweeps, 1);  // the first sweep always runs
  NnlsResult full = nnls_normal_equations(A, b, n, 1000000, 1e-9);
  EXPECT_TRUE(full.converged);
  EXPECT_LE(objective(A, b, full.x, n), objective(A, b, capped.x, n));
}
