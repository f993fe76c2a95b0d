// Dense symmetric positive definite solve by Cholesky, for the small normal equations of the
// Levenberg-Marquardt fits (ipt/exposure_response.cpp: a knots x knots system; calib/pose_refine.cpp:
// 6 per view). A (n x n, row-major, only its lower triangle read) is overwritten by its factor,
// b by the solution. False, with A and b unspecified, when A is not positive definite.
#pragma once
#include <cmath>
#include <cstddef>
#include <vector>

namespace iif {

inline bool solve_spd(std::vector<double>& A, std::vector<double>& b, size_t n) {
  for (size_t j = 0; j < n; ++j) {
    double d = A[j * n + j];
    for (size_t k = 0; k < j; ++k) d -= A[j * n + k] * A[j * n + k];
    if (!(d > 0)) return false;
    d = std::sqrt(d);
    A[j * n + j] = d;
    for (size_t i = j + 1; i < n; ++i) {
      double s = A[i * n + j];
      for (size_t k = 0; k < j; ++k) s -= A[i * n + k] * A[j * n + k];
      A[i * n + j] = s / d;
    }
  }
  for (size_t i = 0; i < n; ++i) {  // L y = b
    for (size_t k = 0; k < i; ++k) b[i] -= A[i * n + k] * b[k];
    b[i] /= A[i * n + i];
  }
  for (size_t i = n; i-- > 0;) {  // L^T x = y
    for (size_t k = i + 1; k < n; ++k) b[i] -= A[k * n + i] * b[k];
    b[i] /= A[i * n + i];
  }
  return true;
}

}  // namespace iif
