#include "ipt/albedo_refine.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace iif::ipt {

double refine_prediction(const RefineObservation& ob, int c, double d, const MonotoneCrf& crf, const RefineOptions& o,
                         double* dpred_dd) {
  const double z = double(ob.albedo[c]) + d;
  const bool a_live = z > 0 && z < 1;  // the field clamps its output to [0, 1]
  const double a = std::clamp(z, 0.0, 1.0);
  const double L = a * ob.coef[c] + ob.rest[c];
  const double e = ob.exposure;
  if (!o.ldr) {
    if (dpred_dd) *dpred_dd = a_live ? e * ob.coef[c] : 0.0;
    return e * L;
  }
  const double x = e * L;
  int k;
  double t;
  crf.locate(x, k, t);
  const double pred = crf.value(c, k) * (1 - t) + crf.value(c, k + 1) * t;
  if (dpred_dd) {
    double slope = 0;
    if (x > 0 && x < 1 && pred < o.clamp && a_live)
      slope = e * (crf.value(c, k + 1) - crf.value(c, k)) / (double(crf.knot(k + 1)) - crf.knot(k));
    *dpred_dd = slope * ob.coef[c];
  }
  return pred;
}

namespace {
// The data residual (target - prediction) of one observation, the clamped loss's for LDR.
double residual(const RefineObservation& ob, int c, double pred, const RefineOptions& o) {
  if (!o.ldr) return double(ob.observed[c]) - pred;
  return std::clamp(double(ob.observed[c]), 0.0, double(o.clamp)) - std::min(pred, double(o.clamp));
}
}  // namespace

double refine_prior_weight(const RefineObservation* obs, size_t n, int c, const MonotoneCrf& crf,
                           const RefineOptions& o, size_t* informative) {
  double jj = 0;
  size_t m = 0;
  for (size_t i = 0; i < n; ++i) {
    double J;
    refine_prediction(obs[i], c, 0.0, crf, o, &J);
    if (J == 0) continue;
    jj += J * J;
    ++m;
  }
  if (informative) *informative = m;
  return m ? o.lambda * jj / double(m) : 0.0;
}

double refine_objective(const RefineObservation* obs, size_t n, int c, double d, double prior_weight,
                        const MonotoneCrf& crf, const RefineOptions& o, double* grad) {
  double f = prior_weight * d * d, g = 2 * prior_weight * d;
  for (size_t i = 0; i < n; ++i) {
    double J;
    const double r = residual(obs[i], c, refine_prediction(obs[i], c, d, crf, o, &J), o);
    f += r * r;
    g -= 2 * r * J;
  }
  if (grad) *grad = g;
  return f;
}

double refine_channel(const RefineObservation* obs, size_t n, int c, double prior_weight, const MonotoneCrf& crf,
                      const RefineOptions& o) {
  double d = 0;
  double f = refine_objective(obs, n, c, d, prior_weight, crf, o);
  for (int it = 0; it < o.iterations; ++it) {
    // The linearised problem's closed form: argmin_s sum (r_i - J_i s)^2 + w (d + s)^2.
    double jr = 0, jj = 0;
    for (size_t i = 0; i < n; ++i) {
      double J;
      const double r = residual(obs[i], c, refine_prediction(obs[i], c, d, crf, o, &J), o);
      jr += J * r;
      jj += J * J;
    }
    if (jj + prior_weight <= 0) break;
    double step = (jr - prior_weight * d) / (jj + prior_weight);
    bool accepted = false;
    for (int h = 0; h < 12 && std::abs(step) > 1e-9; ++h, step *= 0.5) {
      const double next = std::clamp(d + step, -1.0, 1.0);
      const double fn = refine_objective(obs, n, c, next, prior_weight, crf, o);
      if (fn <= f) {
        accepted = std::abs(next - d) > 1e-9;
        d = next;
        f = fn;
        break;
      }
    }
    if (!accepted) break;
  }
  return d;
}

RefineResult refine_cells(const std::vector<RefineObservation>& obs, const MonotoneCrf& crf, const RefineOptions& o) {
  std::vector<size_t> start;
  for (size_t i = 0; i < obs.size(); ++i) {
    if (i > 0 && obs[i].cell < obs[i - 1].cell) throw std::invalid_argument("refine_cells: observations not sorted by cell");
    if (i == 0 || obs[i].cell != obs[i - 1].cell) start.push_back(i);
  }
  start.push_back(obs.size());
  const size_t cells = start.size() - 1;
  std::vector<Vec3f> delta(cells, Vec3f(0));
  std::vector<uint8_t> refined(cells, 0);
  std::vector<double> before(cells, 0), after(cells, 0);
  tbb::parallel_for(size_t(0), cells, [&](size_t k) {
    const RefineObservation* p = obs.data() + start[k];
    const size_t n = start[k + 1] - start[k];
    double w[3];
    size_t informative = n;
    for (int c = 0; c < 3; ++c) {
      size_t m;
      w[c] = refine_prior_weight(p, n, c, crf, o, &m);
      informative = std::min(informative, m);
    }
    refined[k] = informative >= o.min_observations && informative > 0;
    for (int c = 0; c < 3; ++c) {
      before[k] += refine_objective(p, n, c, 0.0, 0.0, crf, o);
      if (refined[k]) delta[k][c] = float(refine_channel(p, n, c, w[c], crf, o));
      after[k] += refine_objective(p, n, c, delta[k][c], 0.0, crf, o);
    }
  });
  RefineResult res;
  res.cells_seen = cells;
  double change = 0;
  for (size_t k = 0; k < cells; ++k) {
    res.loss_before += before[k];
    res.loss_after += after[k];
    if (!refined[k]) {
      ++res.cells_kept;
      continue;
    }
    ++res.cells_refined;
    change += std::abs(delta[k].x) + std::abs(delta[k].y) + std::abs(delta[k].z);
    if (delta[k].x == 0 && delta[k].y == 0 && delta[k].z == 0) continue;
    res.cells.push_back(obs[start[k]].cell);
    res.delta.push_back(delta[k]);
  }
  if (res.cells_refined) res.mean_abs_change = change / (3.0 * double(res.cells_refined));
  if (!obs.empty()) {
    res.loss_before /= 3.0 * double(obs.size());
    res.loss_after /= 3.0 * double(obs.size());
  }
  return res;
}

}  // namespace iif::ipt
