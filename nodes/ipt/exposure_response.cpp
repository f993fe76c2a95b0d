#include "ipt/exposure_response.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/rng.h"
#include "core/spd_solve.h"

namespace iif::ipt {
std::vector<ExposureGroup> exposure_groups(const Scene& scene, const GBuffers& gb, const MaterialField* materials,
                                          const ExposureResponseOptions& o) {
  const size_t nv = scene.views.size();
  if (gb.views.size() != nv) throw std::invalid_argument("exposure_groups: G-buffer and scene view counts differ");
  Vec3f lo(1e30f), hi(-1e30f);
  for (const Vec3f& p : scene.mesh.positions) lo = vmin(lo, p), hi = vmax(hi, p);
  const float tol = o.max_distance * std::max(max_component(hi - lo), 1e-6f);
  std::vector<float> log_e(nv);
  for (size_t v = 0; v < nv; ++v) log_e[v] = std::log(scene.views[v].exposure > 0 ? scene.views[v].exposure : 1.0f);
  std::vector<std::vector<ExposureGroup>> per_view(nv);
  tbb::parallel_for(size_t(0), nv, [&](size_t va) {
    const GBuffer& ga = gb.views[va];
    const Image& ia = scene.views[va].image;
    std::vector<Vec3f> pos;
    std::vector<int32_t> obj;
    std::vector<Vec2f> pix;
    for (int y = 0; y < ga.height; y += o.pixel_stride)
      for (int x = 0; x < ga.width; x += o.pixel_stride) {
        const GSample& s = ga.at(x, y);
        if (!s.valid()) continue;
        pos.push_back(s.position);
        obj.push_back(s.object);
        pix.push_back(Vec2f{float(x), float(y)});
      }
    std::vector<uint8_t> keep(pos.size(), 1);
    if (materials && !pos.empty()) {
      std::vector<MaterialSample> m(pos.size());
      materials->query(int(va), pos.data(), obj.data(), pos.size(), m.data());
      for (size_t i = 0; i < pos.size(); ++i)
        keep[i] = m[i].roughness >= o.min_roughness && m[i].metallic <= o.max_metallic;
    }
    Pcg32 rng(o.seed, va);
    auto& out = per_view[va];
    for (size_t i = 0; i < pos.size(); ++i) {
      if (!keep[i] || nv < 2) continue;
      ExposureGroup group;
      group.pixels.push_back(rgb_at(ia, int(pix[i].x), int(pix[i].y)));
      group.log_exposure.push_back(log_e[va]);
      for (int j = 0; j < o.partners; ++j) {
        size_t vb = size_t(rng.uniform() * float(nv - 1));
        vb = std::min(vb, nv - 2);
        if (vb >= va) ++vb;
        if (std::abs(log_e[va] - log_e[vb]) < 0.02f) continue;  // equal exposures say nothing about f's shape
        const Camera& cb = scene.views[vb].camera;
        Vec2f uv;
        if (!cb.project(pos[i], uv)) continue;
        const int xb = int(std::floor(uv.x)), yb = int(std::floor(uv.y));
        if (xb < 1 || yb < 1 || xb >= cb.width - 1 || yb >= cb.height - 1) continue;
        const GBuffer& gbb = gb.views[vb];
        // The partner pixel and its 8 neighbours must see the same surface there: no occlusion,
        // no depth edge (where the reading depends on the sub-pixel pose).
        bool same = true;
        for (int dy = -1; dy <= 1 && same; ++dy)
          for (int dx = -1; dx <= 1 && same; ++dx) {
            const GSample& s = gbb.at(xb + dx, yb + dy);
            same = s.valid() && s.object == obj[i] && length(s.position - pos[i]) < (dx || dy ? 3 : 1) * tol;
          }
        if (!same) continue;
        group.pixels.push_back(rgb_at(scene.views[vb].image, xb, yb));
        group.log_exposure.push_back(log_e[vb]);
      }
      if (group.pixels.size() > 1) out.push_back(std::move(group));
    }
  });
  std::vector<ExposureGroup> groups;
  for (auto& g : per_view)
    for (auto& group : g) groups.push_back(std::move(group));
  return groups;
}

double log_exposure_spread(const Scene& scene) {
  if (scene.views.empty()) return 0.0;
  double lo = 1e30, hi = -1e30;
  for (const View& v : scene.views) {
    const double le = std::log(v.exposure > 0 ? double(v.exposure) : 1.0);
    lo = std::min(lo, le), hi = std::max(hi, le);
  }
  return hi - lo;
}

ExposureResponse solve_exposure_response(const std::vector<ExposureGroup>& groups, double log_spread,
                                         const ExposureResponseOptions& o, int intervals) {
  ExposureResponse r;
  r.crf = MonotoneCrf::gamma(2.2f, intervals);
  r.log_exposure_spread = log_spread;
  if (o.knots < 3) throw std::invalid_argument("solve_exposure_response: knots >= 3");
  if (log_spread < o.min_log_spread) {
    r.why = "the views' exposures differ by " + std::to_string(std::exp(log_spread)) +
            "x at most: too little to tell the response from a power law";
    return r;
  }
  const int K = o.knots;
  const double lx_min = std::log(double(o.x_min));
  // f(x) on the knots x_k = exp(lx_min (1 - k / (K - 1))): f(x) = (1 - t) F_k + t F_{k+1}; below
  // x_min linear to 0 (F_0 x / x_min), above 1 clamped.
  auto locate_x = [&](double x, int& k, double& t) {
    const double u = (std::log(std::max(x, 1e-30)) - lx_min) / -lx_min * (K - 1);
    k = std::clamp(int(std::floor(u)), 0, K - 2);
    t = std::clamp(u - k, 0.0, 1.0);
  };
  CrfTable table;
  for (int c = 0; c < 3; ++c) {
    // The usable readings, grouped per point (at least two exposures apart).
    std::vector<size_t> begin{0};
    std::vector<float> pv, le;
    for (const ExposureGroup& g : groups) {
      size_t n = 0;
      float lo = 1e30f, hi = -1e30f;
      for (size_t v = 0; v < g.pixels.size(); ++v) {
        const float p = g.pixels[v][c];
        if (p < o.dark || p >= kSaturatedPixel) continue;
        pv.push_back(p);
        le.push_back(g.log_exposure[v]);
        lo = std::min(lo, g.log_exposure[v]), hi = std::max(hi, g.log_exposure[v]);
        ++n;
      }
      if (n >= 2 && hi - lo >= 0.02f) {
        begin.push_back(pv.size());
      } else {
        pv.resize(begin.back());
        le.resize(begin.back());
      }
    }
    const size_t ng = begin.size() - 1, nr = pv.size();
    r.readings[size_t(c)] = nr;
    if (nr < o.min_readings) {
      r.why = "channel " + std::to_string(c) + ": " + std::to_string(nr) +
              " usable readings of points seen at two exposures (" + std::to_string(o.min_readings) + " needed)";
      r.crf = MonotoneCrf::gamma(2.2f, intervals);
      return r;
    }
    // Start: the guess f(x) = x^(1/2.2); radiances from it (mean of ln(g(p) / e)).
    std::vector<double> F(static_cast<size_t>(K), 0.0);
    for (int k = 0; k < K; ++k) F[size_t(k)] = std::exp(lx_min * (1.0 - double(k) / (K - 1)) / 2.2);
    std::vector<double> lX(ng), robust(nr, 1.0);
    for (size_t j = 0; j < ng; ++j) {
      double s = 0;
      for (size_t i = begin[j]; i < begin[j + 1]; ++i) s += 2.2 * std::log(double(pv[i])) - le[i];
      lX[j] = s / double(begin[j + 1] - begin[j]);
    }
    auto f_at = [&](double x, double* slope_dlnx) {
      if (x >= 1) {
        if (slope_dlnx) *slope_dlnx = 0;
        return F[size_t(K - 1)];
      }
      if (x <= o.x_min) {
        if (slope_dlnx) *slope_dlnx = F[0] * x / o.x_min;
        return F[0] * x / o.x_min;
      }
      int k;
      double t;
      locate_x(x, k, t);
      if (slope_dlnx) *slope_dlnx = (F[size_t(k + 1)] - F[size_t(k)]) / (-lx_min / (K - 1));
      return (1 - t) * F[size_t(k)] + t * F[size_t(k + 1)];
    };
    // Jacobian of reading i's prediction f(exp(lX_j + le_i)) in F (two knots, or F_0 below x_min).
    struct Grad { int k0, k1; double c0, c1, dx; };
    auto grad = [&](size_t j, size_t i, double& pred) {
      const double x = std::exp(lX[j] + le[i]);
      Grad g{0, 0, 0, 0, 0};
      pred = f_at(x, &g.dx);
      if (x >= 1) {
        g.k0 = g.k1 = K - 1;
      } else if (x <= o.x_min) {
        g.c0 = x / o.x_min;
      } else {
        double t;
        locate_x(x, g.k0, t);
        g.k1 = g.k0 + 1;
        g.c0 = 1 - t, g.c1 = t;
      }
      return g;
    };
    // Second difference of ln f over ln x at knot k: 0 for a power law, the prior.
    auto log_curvature = [&](int k) {
      return std::log(std::max(F[size_t(k - 1)], 1e-9)) - 2 * std::log(std::max(F[size_t(k)], 1e-9)) +
             std::log(std::max(F[size_t(k + 1)], 1e-9));
    };
    auto cost = [&]() {
      double e = 0, data_weight = 0;
      for (size_t j = 0; j < ng; ++j)
        for (size_t i = begin[j]; i < begin[j + 1]; ++i) {
          const double d = pv[i] - f_at(std::exp(lX[j] + le[i]), nullptr);
          e += robust[i] * d * d;
          data_weight += robust[i];
        }
      double sm = 0;
      for (int k = 1; k + 1 < K; ++k) {
        const double d2 = log_curvature(k);
        sm += d2 * d2;
      }
      return e + o.smoothness * data_weight / K * sm;
    };
    // Joint Levenberg-Marquardt on (F, ln X): the radiances are eliminated per point (their
    // block is diagonal), leaving a K x K system in F (Schur complement). F_{K-1} = f(1) = 1 stays.
    double mu = 1e-3, current = cost();
    for (int it = 0; it < o.iterations; ++it) {
      std::vector<double> S(size_t(K) * K, 0.0), bS(size_t(K), 0.0), dXd(ng), bX(ng);
      std::vector<std::vector<std::pair<int, double>>> aj(ng);
      double data_weight = 0;
      for (size_t j = 0; j < ng; ++j) {
        double d = 0, bx = 0;
        std::vector<std::pair<int, double>>& a = aj[j];
        for (size_t i = begin[j]; i < begin[j + 1]; ++i) {
          double pred;
          const Grad g = grad(j, i, pred);
          const double w = robust[i], res = pv[i] - pred;
          data_weight += w;
          const int ks[2] = {g.k0, g.k1};
          const double cs[2] = {g.c0, g.c1};
          for (int m = 0; m < 2; ++m) {
            if (cs[m] == 0) continue;
            bS[size_t(ks[m])] += w * cs[m] * res;
            for (int n2 = 0; n2 < 2; ++n2)
              if (cs[n2] != 0) S[size_t(ks[m]) * K + ks[n2]] += w * cs[m] * cs[n2];
            bool found = false;
            for (auto& [k, v] : a)
              if (k == ks[m]) v += w * cs[m] * g.dx, found = true;
            if (!found) a.emplace_back(ks[m], w * cs[m] * g.dx);
          }
          d += w * g.dx * g.dx;
          bx += w * g.dx * res;
        }
        dXd[j] = d * (1 + mu) + 1e-12;
        bX[j] = bx;
        for (const auto& [k, v] : a) {
          bS[size_t(k)] -= v * bx / dXd[j];
          for (const auto& [k2, v2] : a) S[size_t(k) * K + k2] -= v * v2 / dXd[j];
        }
      }
      const double lambda = o.smoothness * data_weight / K;
      for (int k = 1; k + 1 < K; ++k) {
        const int idx[3] = {k - 1, k, k + 1};
        const double coef[3] = {1 / std::max(F[size_t(k - 1)], 1e-9), -2 / std::max(F[size_t(k)], 1e-9),
                                1 / std::max(F[size_t(k + 1)], 1e-9)};
        const double d2 = log_curvature(k);
        for (int m = 0; m < 3; ++m) {
          bS[size_t(idx[m])] -= lambda * coef[m] * d2;
          for (int n2 = 0; n2 < 3; ++n2) S[size_t(idx[m]) * K + idx[n2]] += lambda * coef[m] * coef[n2];
        }
      }
      for (int k = 0; k < K; ++k) S[size_t(k) * K + k] *= (1 + mu), S[size_t(k) * K + k] += 1e-9 * (data_weight + 1);
      for (int k = 0; k < K; ++k) S[size_t(K - 1) * K + k] = S[size_t(k) * K + (K - 1)] = 0;  // F_{K-1} fixed
      S[size_t(K - 1) * K + (K - 1)] = 1;
      bS[size_t(K - 1)] = 0;
      std::vector<double> dF = bS;
      if (!solve_spd(S, dF, size_t(K))) {
        mu *= 10;
        continue;
      }
      const std::vector<double> F_old = F, lX_old = lX;
      for (int k = 0; k < K; ++k) F[size_t(k)] += dF[size_t(k)];
      for (int k = K - 2; k >= 0; --k) F[size_t(k)] = std::clamp(F[size_t(k)], 0.0, F[size_t(k + 1)] - 1e-7);
      for (size_t j = 0; j < ng; ++j) {
        double ad = 0;
        for (const auto& [k, v] : aj[j]) ad += v * dF[size_t(k)];
        lX[j] += std::clamp((bX[j] - ad) / dXd[j], -1.0, 1.0);
      }
      const double next = cost();
      if (next < current) {
        current = next;
        mu = std::max(mu * 0.3, 1e-7);
      } else {
        F = F_old, lX = lX_old;
        mu *= 10;
      }
      if (it == 2 || it == o.iterations / 2) {  // Huber weights from the median absolute residual
        std::vector<double> absr;
        for (size_t j = 0; j < ng; ++j)
          for (size_t i = begin[j]; i < begin[j + 1]; ++i) absr.push_back(std::abs(pv[i] - f_at(std::exp(lX[j] + le[i]), nullptr)));
        std::vector<double> sorted = absr;
        std::nth_element(sorted.begin(), sorted.begin() + ptrdiff_t(nr / 2), sorted.end());
        const double delta = std::max(1.5 * 1.4826 * sorted[nr / 2], 1e-4);
        for (size_t i = 0; i < nr; ++i) robust[i] = absr[i] <= delta ? 1.0 : delta / absr[i];
        current = cost();
      }
    }
    {
      double ss = 0;
      for (size_t j = 0; j < ng; ++j)
        for (size_t i = begin[j]; i < begin[j + 1]; ++i) {
          const double d = pv[i] - f_at(std::exp(lX[j] + le[i]), nullptr);
          ss += d * d;
        }
      r.residual_rms[size_t(c)] = std::sqrt(ss / double(nr));
    }
    const int n = 1024;
    auto& curve = table.curve[c];
    curve.resize(n);
    for (int i = 0; i < n; ++i) curve[size_t(i)] = float(f_at(double(i) / (n - 1), nullptr));
    curve[0] = 0;
  }
  r.crf = MonotoneCrf::from_table(table, intervals);
  r.determined = true;
  return r;
}

}  // namespace iif::ipt
