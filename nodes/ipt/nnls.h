// Non-negative least squares on the normal equations: minimise x^T A x / 2 - b^T x subject to
// x >= 0, A symmetric positive semi-definite (n x n, row-major). Projected Gauss-Seidel: each
// coordinate step is the exact minimiser along that axis clipped at 0, so the objective never
// increases; it converges for any PSD A (Hildreth / Luo-Tseng). Coordinates with A_ii = 0 carry
// no information and are set to 0.
// Bounded: at most max_sweeps sweeps and, when max_seconds > 0, that much wall-clock time (checked
// once per sweep); `converged` says whether the tolerance was reached. A sweep costs n^2, so a
// solve with thousands of unknowns (every triangle of a saturated scene detected as an emitter)
// would otherwise run for hours; the caller warns when it stopped early (x is then the last
// iterate, which is feasible and has never increased the objective).
#pragma once
#include <vector>

namespace iif::ipt {

struct NnlsResult {
  std::vector<double> x;
  int sweeps = 0;
  double max_step = 0;  // largest change in the last sweep
  bool converged = false;
  bool timed_out = false;  // stopped by max_seconds (else, when not converged, by max_sweeps)
};

NnlsResult nnls_normal_equations(const std::vector<double>& A, const std::vector<double>& b, int n,
                                 int max_sweeps = 10000, double tolerance = 1e-12, double max_seconds = 0);

}  // namespace iif::ipt
