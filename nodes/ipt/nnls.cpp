#include "ipt/nnls.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace iif::ipt {

NnlsResult nnls_normal_equations(const std::vector<double>& A, const std::vector<double>& b, int n, int max_sweeps,
                                 double tolerance, double max_seconds) {
  if (A.size() != size_t(n) * n || b.size() != size_t(n)) throw std::invalid_argument("nnls: size mismatch");
  NnlsResult r;
  r.x.assign(n, 0.0);
  std::vector<double> grad(n);  // A x - b, kept up to date
  for (int i = 0; i < n; ++i) grad[i] = -b[i];
  double scale = 0;
  for (int i = 0; i < n; ++i) scale = std::max(scale, std::abs(A[size_t(i) * n + i]));
  const auto start = std::chrono::steady_clock::now();
  for (r.sweeps = 0; r.sweeps < max_sweeps; ++r.sweeps) {
    if (max_seconds > 0 && r.sweeps > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > max_seconds) {
      r.timed_out = true;
      break;
    }
    double max_step = 0, max_x = 0;
    for (int i = 0; i < n; ++i) {
      double aii = A[size_t(i) * n + i];
      if (!(aii > 1e-14 * scale)) continue;
      double xi = std::max(0.0, r.x[i] - grad[i] / aii);
      double d = xi - r.x[i];
      if (d != 0) {
        for (int j = 0; j < n; ++j) grad[j] += A[size_t(j) * n + i] * d;
        r.x[i] = xi;
      }
      max_step = std::max(max_step, std::abs(d));
      max_x = std::max(max_x, xi);
    }
    r.max_step = max_step;
    if (max_step <= tolerance * std::max(max_x, 1e-30)) {
      ++r.sweeps;
      r.converged = true;
      break;
    }
  }
  return r;
}

}  // namespace iif::ipt
