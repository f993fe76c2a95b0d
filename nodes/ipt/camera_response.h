// A camera response that is monotone by construction (docs/method.md §9.2, the IRIS role with a
// different parametrisation): per channel a piecewise-linear curve on K intervals whose increments
// are softplus(u_j) > 0, normalised so that f(0) = 0 and f(1) = 1. Knots sit at x_k = (k/K)^2 so
// that the steep dark end of gamma-like responses gets most of them. Because every increment is
// positive, the curve can never fold over: the 0.1 * sum relu(-dCRF) penalty of the published
// loss is identically zero here, and the inverse is a plain search.
#pragma once
#include <array>
#include <vector>

#include "scene/scene.h"

namespace iif::ipt {

// An LDR channel at or above this is saturated: the true radiance is at least its inverse
// response, by how much is unknown.
constexpr float kSaturatedPixel = 0.99f;

class MonotoneCrf {
 public:
  explicit MonotoneCrf(int intervals = 32);  // identity curve
  static MonotoneCrf gamma(float g, int intervals = 32);  // f(x) = x^(1/g)
  static MonotoneCrf from_table(const CrfTable& table, int intervals = 32);  // least-knot fit of a table

  int intervals() const { return k_; }
  float knot(int k) const;  // x_k
  // Raw parameters: 3 x K, u[c * K + j]. set_params recomputes the knot values.
  const std::vector<double>& params() const { return u_; }
  void set_params(const std::vector<double>& u);
  double value(int c, int k) const { return v_[c][k]; }  // f_c(x_k), K + 1 values per channel

  float apply(int c, float x) const;       // x clamped to [0, 1]
  float derivative(int c, float x) const;  // df/dx of the linear piece holding x
  float inverse(int c, float y) const;     // y clamped to [0, 1]
  // The linear piece holding x: f(x) = (1 - t) v_k + t v_{k+1}.
  void locate(float x, int& k, float& t) const;
  void locate(double x, int& k, double& t) const;  // the same in double (the fit's gradients)
  // Chain rule from dLoss/dv (3 x (K+1)) to dLoss/du (3 x K), added into grad_u.
  void backprop_values(const std::vector<double>& grad_v, std::vector<double>& grad_u) const;

  CrfTable table(int samples = 1024) const;

 private:
  void update_values();
  int k_;
  std::vector<double> u_;
  std::array<std::vector<double>, 3> v_;
};

double softplus(double u);
double softplus_inverse(double y);  // y > 0

}  // namespace iif::ipt
