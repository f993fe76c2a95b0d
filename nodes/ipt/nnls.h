// Non-negative least squares on the normal equations: minimise x^T A x / 2 - b^T x subject to
// x >= 0, A symmetric positive semi-definite (n x n, row-major). Projected Gauss-Seidel: each
// coordinate step is the exact minimiser along that axis clipped at 0, so the objective never
// increases; it converges for any PSD A (Hildreth / Luo-Tseng). Coordinates with A_ii = 0 carry
// no information and are set to 0.
#pragma once
#include <vector>

namespace iif::ipt {

struct NnlsResult {
  std::vector<double> x;
  int sweeps = 0;
  double max_step = 0;  // largest change in the last sweep
};

NnlsResult nnls_normal_equations(const std::vector<double>& A, const std::vector<double>& b, int n,
                                 int max_sweeps = 10000, double tolerance = 1e-12);

}  // namespace iif::ipt
