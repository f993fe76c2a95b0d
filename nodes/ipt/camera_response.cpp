#include "ipt/camera_response.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace iif::ipt {

double softplus(double u) { return u > 30 ? u : std::log1p(std::exp(u)); }
double softplus_inverse(double y) { return y > 30 ? y : std::log(std::expm1(std::max(y, 1e-12))); }

MonotoneCrf::MonotoneCrf(int intervals) : k_(intervals) {
  if (k_ < 1) throw std::invalid_argument("MonotoneCrf: need at least one interval");
  u_.resize(3 * size_t(k_));
  // Identity: increments equal to the knot spacing.
  for (int c = 0; c < 3; ++c)
    for (int j = 0; j < k_; ++j) u_[c * k_ + j] = softplus_inverse(knot(j + 1) - knot(j));
  update_values();
}

float MonotoneCrf::knot(int k) const {
  float s = float(k) / float(k_);
  return s * s;
}

MonotoneCrf MonotoneCrf::gamma(float g, int intervals) {
  MonotoneCrf crf(intervals);
  std::vector<double> u(crf.u_.size());
  for (int c = 0; c < 3; ++c)
    for (int j = 0; j < intervals; ++j) {
      double d = std::pow(double(crf.knot(j + 1)), 1.0 / g) - std::pow(double(crf.knot(j)), 1.0 / g);
      u[c * intervals + j] = softplus_inverse(std::max(d, 1e-9));
    }
  crf.set_params(u);
  return crf;
}

MonotoneCrf MonotoneCrf::from_table(const CrfTable& table, int intervals) {
  MonotoneCrf crf(intervals);
  if (table.empty()) return crf;
  std::vector<double> u(crf.u_.size());
  for (int c = 0; c < 3; ++c) {
    const auto& t = table.curve[c];
    if (t.size() < 2) throw std::invalid_argument("MonotoneCrf::from_table: table needs >= 2 samples");
    auto sample = [&](float x) {
      float p = x * float(t.size() - 1);
      size_t i = std::min(size_t(p), t.size() - 2);
      float f = p - float(i);
      return double(t[i]) * (1 - f) + double(t[i + 1]) * f;
    };
    double lo = sample(0), hi = sample(1), span = std::max(hi - lo, 1e-9);
    for (int j = 0; j < intervals; ++j) {
      double d = (sample(crf.knot(j + 1)) - sample(crf.knot(j))) / span;
      u[c * intervals + j] = softplus_inverse(std::max(d, 1e-7));
    }
  }
  crf.set_params(u);
  return crf;
}

void MonotoneCrf::set_params(const std::vector<double>& u) {
  if (u.size() != u_.size()) throw std::invalid_argument("MonotoneCrf::set_params: wrong size");
  u_ = u;
  update_values();
}

void MonotoneCrf::update_values() {
  for (int c = 0; c < 3; ++c) {
    auto& v = v_[c];
    v.assign(k_ + 1, 0.0);
    double s = 0;
    for (int j = 0; j < k_; ++j) {
      s += softplus(u_[c * k_ + j]);
      v[j + 1] = s;
    }
    for (auto& x : v) x /= s;
    v[k_] = 1.0;
  }
}

void MonotoneCrf::locate(float x, int& k, float& t) const {
  x = std::clamp(x, 0.0f, 1.0f);
  k = std::min(int(std::sqrt(x) * float(k_)), k_ - 1);
  // sqrt rounding can put x one piece off; fix it.
  while (k > 0 && x < knot(k)) --k;
  while (k < k_ - 1 && x >= knot(k + 1)) ++k;
  float a = knot(k), b = knot(k + 1);
  t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
}

void MonotoneCrf::locate(double x, int& k, double& t) const {
  x = std::clamp(x, 0.0, 1.0);
  k = std::min(int(std::sqrt(x) * k_), k_ - 1);
  while (k > 0 && x < knot(k)) --k;
  while (k < k_ - 1 && x >= knot(k + 1)) ++k;
  double a = knot(k), b = knot(k + 1);
  t = std::clamp((x - a) / (b - a), 0.0, 1.0);
}

float MonotoneCrf::apply(int c, float x) const {
  int k;
  float t;
  locate(x, k, t);
  return float(v_[c][k] * (1 - t) + v_[c][k + 1] * t);
}

float MonotoneCrf::derivative(int c, float x) const {
  int k;
  float t;
  locate(x, k, t);
  return float((v_[c][k + 1] - v_[c][k]) / double(knot(k + 1) - knot(k)));
}

float MonotoneCrf::inverse(int c, float y) const {
  const auto& v = v_[c];
  double yy = std::clamp(double(y), 0.0, 1.0);
  auto it = std::upper_bound(v.begin(), v.end(), yy);
  int k = std::clamp(int(it - v.begin()) - 1, 0, k_ - 1);
  double d = v[k + 1] - v[k];
  double t = d > 0 ? std::clamp((yy - v[k]) / d, 0.0, 1.0) : 0.0;
  return float(knot(k) + t * (knot(k + 1) - knot(k)));
}

void MonotoneCrf::backprop_values(const std::vector<double>& grad_v, std::vector<double>& grad_u) const {
  // v_k = S_k / S_K with S_k = sum_{j<k} delta_j, delta_j = softplus(u_j):
  // dv_k/ddelta_j = ([j < k] - v_k) / S_K.
  for (int c = 0; c < 3; ++c) {
    double total = 0;
    for (int j = 0; j < k_; ++j) total += softplus(u_[c * k_ + j]);
    const double* g = &grad_v[c * (k_ + 1)];
    const auto& v = v_[c];
    double gv = 0;  // sum_k g_k v_k
    for (int k = 0; k <= k_; ++k) gv += g[k] * v[k];
    double suffix = 0;  // sum_{k > j} g_k
    std::vector<double> suf(k_ + 1, 0.0);
    for (int k = k_; k >= 0; --k) {
      suf[k] = suffix;
      suffix += g[k];
    }
    for (int j = 0; j < k_; ++j) {
      double gdelta = (suf[j] - gv) / total;
      double uj = u_[c * k_ + j];
      grad_u[c * k_ + j] += gdelta / (1.0 + std::exp(-uj));  // softplus' = sigmoid
    }
  }
}

CrfTable MonotoneCrf::table(int samples) const {
  CrfTable t;
  for (int c = 0; c < 3; ++c) {
    t.curve[c].resize(samples);
    for (int i = 0; i < samples; ++i) t.curve[c][i] = apply(c, float(i) / float(samples - 1));
  }
  return t;
}

}  // namespace iif::ipt
