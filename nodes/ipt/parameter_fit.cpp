#include "ipt/parameter_fit.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/rng.h"

namespace iif::ipt {

FitParams FitParams::identity(size_t objects, const MonotoneCrf& crf) {
  FitParams p{std::vector<double>(objects * kObjectParams, 0.0), crf};
  for (size_t o = 0; o < objects; ++o) {
    double* t = &p.object[o * kObjectParams];
    t[0] = t[4] = t[8] = 1;  // A = I
    t[12] = 1;               // ar
    t[14] = 1;               // am
  }
  return p;
}

void apply_object_transform(const double* t, const Vec3f& a0, float r0, float m0, Vec3f& a, float& r, float& m) {
  for (int c = 0; c < 3; ++c)
    a[c] = float(std::clamp(t[3 * c] * a0.x + t[3 * c + 1] * a0.y + t[3 * c + 2] * a0.z + t[9 + c], 0.0, 1.0));
  r = float(std::clamp(t[12] * r0 + t[13], kMinRoughness, 1.0));
  m = float(std::clamp(t[14] * m0 + t[15], 0.0, 1.0));
}

namespace {

struct Grad {
  std::vector<double> obj, crf_v;  // crf_v: dLoss/dv, 3 x (K + 1)
  LossParts loss;
};

// Linear interpolation position of r among the levels.
void level_of(const std::vector<float>& lv, double r, int& l, double& u, double& inv_span) {
  const int L = int(lv.size());
  if (L == 1) {
    l = 0, u = 0, inv_span = 0;
    return;
  }
  l = 0;
  while (l < L - 2 && r > lv[l + 1]) ++l;
  inv_span = 1.0 / (double(lv[l + 1]) - lv[l]);
  u = std::clamp((r - lv[l]) * inv_span, 0.0, 1.0);
}

void accumulate(const FitData& d, const FitParams& p, const FitOptions& o, const uint32_t* idx, size_t count,
                double inv_data, double inv_pix, bool want_grad, Grad& g) {
  const int L = int(d.levels.size());
  const int K = p.crf.intervals();
  for (size_t q = 0; q < count; ++q) {
    const uint32_t i = idx[q];
    const int obj = d.object[i];
    const double* t = &p.object[size_t(obj) * kObjectParams];
    const Vec3f& a0 = d.albedo[i];
    const float r0 = d.roughness[i], m0 = d.metallic[i];
    // Forward with clamp masks.
    double a[3];
    bool a_live[3];
    for (int c = 0; c < 3; ++c) {
      double z = t[3 * c] * a0.x + t[3 * c + 1] * a0.y + t[3 * c + 2] * a0.z + t[9 + c];
      a_live[c] = z > 0 && z < 1;
      a[c] = std::clamp(z, 0.0, 1.0);
    }
    const bool spec = d.object_specular.empty() || d.object_specular[size_t(obj)];
    double rz = spec ? t[12] * r0 + t[13] : r0, mz = spec ? t[14] * m0 + t[15] : m0;
    const bool r_live = spec && rz > kMinRoughness && rz < 1, m_live = spec && mz > 0 && mz < 1;
    const double r = std::clamp(rz, kMinRoughness, 1.0), m = std::clamp(mz, 0.0, 1.0);
    int l;
    double u, inv_span;
    level_of(d.levels, r, l, u, inv_span);
    const int l1 = std::min(l + 1, L - 1);
    const Vec3f& S0a = d.S0[size_t(i) * L + l];
    const Vec3f& S0b = d.S0[size_t(i) * L + l1];
    const Vec3f& S1a = d.S1[size_t(i) * L + l];
    const Vec3f& S1b = d.S1[size_t(i) * L + l1];
    double dl_da[3] = {0, 0, 0}, dl_dr = 0, dl_dm = 0;
    for (int c = 0; c < 3; ++c) {
      const double s0 = (1 - u) * S0a[c] + u * S0b[c], s1 = (1 - u) * S1a[c] + u * S1b[c];
      const double ds0 = (S0b[c] - S0a[c]) * inv_span, ds1 = (S1b[c] - S1a[c]) * inv_span;
      const double kd = a[c] * (1 - m), ks = 0.04 * (1 - m) + a[c] * m;
      const double Lc = kd * d.D[i][c] + ks * s0 + s1 + d.Le[i][c];
      const double ex = d.exposure[i];
      double pred, dpred_dL = 0, res;
      int kk = 0;
      double tt = 0;
      if (o.ldr) {
        const double x = ex * Lc;
        p.crf.locate(x, kk, tt);
        pred = p.crf.value(c, kk) * (1 - tt) + p.crf.value(c, kk + 1) * tt;
        if (x > 0 && x < 1) dpred_dL = ex * (p.crf.value(c, kk + 1) - p.crf.value(c, kk)) /
                                       double(p.crf.knot(kk + 1) - p.crf.knot(kk));
        const double target = std::clamp(double(d.observed[i][c]), 0.0, double(o.clamp));
        res = std::min(pred, double(o.clamp)) - target;
        if (pred >= o.clamp) dpred_dL = 0;
      } else {
        pred = ex * Lc;
        dpred_dL = ex;
        res = pred - d.observed[i][c];
      }
      g.loss.data += res * res * inv_data;
      if (!want_grad) continue;
      const double gpred = 2 * res * inv_data;
      if (o.ldr && o.fit_crf && !(pred >= o.clamp)) {
        g.crf_v[c * (K + 1) + kk] += gpred * (1 - tt);
        g.crf_v[c * (K + 1) + kk + 1] += gpred * tt;
      }
      const double gL = gpred * dpred_dL;
      dl_da[c] += gL * ((1 - m) * d.D[i][c] + m * s0);
      dl_dm += gL * (-a[c] * d.D[i][c] + (a[c] - 0.04) * s0);
      dl_dr += gL * (ks * ds0 + ds1);
    }
    // Regularisers: mean over the batch's pixels.
    g.loss.roughness += o.w_roughness * std::abs(r - 1) * inv_pix;
    g.loss.metallic += o.w_metallic * std::abs(m) * inv_pix;
    if (!want_grad) continue;
    dl_dr += o.w_roughness * (r < 1 ? -1.0 : 0.0) * inv_pix;
    dl_dm += o.w_metallic * (m > 0 ? 1.0 : 0.0) * inv_pix;
    double* go = &g.obj[size_t(obj) * kObjectParams];
    for (int c = 0; c < 3; ++c) {
      if (!a_live[c]) continue;
      go[3 * c] += dl_da[c] * a0.x;
      go[3 * c + 1] += dl_da[c] * a0.y;
      go[3 * c + 2] += dl_da[c] * a0.z;
      go[9 + c] += dl_da[c];
    }
    if (r_live) {
      go[12] += dl_dr * r0;
      go[13] += dl_dr;
    }
    if (m_live) {
      go[14] += dl_dm * m0;
      go[15] += dl_dm;
    }
  }
}

}  // namespace

LossParts fit_loss(const FitData& d, const FitParams& p, const std::vector<double>& crf_init,
                   const std::vector<uint32_t>& batch, const FitOptions& o, std::vector<double>* grad_object,
                   std::vector<double>* grad_crf) {
  const bool want = grad_object != nullptr;
  const int K = p.crf.intervals();
  const size_t chunks = std::min<size_t>(64, std::max<size_t>(1, batch.size() / 512));
  std::vector<Grad> parts(chunks);
  const double inv_pix = batch.empty() ? 0.0 : 1.0 / double(batch.size());
  const double inv_data = inv_pix / 3.0;
  tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
    Grad& g = parts[c];
    if (want) {
      g.obj.assign(p.object.size(), 0.0);
      g.crf_v.assign(3 * size_t(K + 1), 0.0);
    }
    size_t b = batch.size() * c / chunks, e = batch.size() * (c + 1) / chunks;
    accumulate(d, p, o, batch.data() + b, e - b, inv_data, inv_pix, want, g);
  });
  // Fixed-order reduction: deterministic for any thread count.
  LossParts loss;
  if (want) {
    grad_object->assign(p.object.size(), 0.0);
    if (grad_crf) grad_crf->assign(p.crf.params().size(), 0.0);
  }
  std::vector<double> gv(3 * size_t(K + 1), 0.0);
  for (auto& g : parts) {
    loss.data += g.loss.data;
    loss.roughness += g.loss.roughness;
    loss.metallic += g.loss.metallic;
    if (!want) continue;
    for (size_t k = 0; k < g.obj.size(); ++k) (*grad_object)[k] += g.obj[k];
    for (size_t k = 0; k < gv.size(); ++k) gv[k] += g.crf_v[k];
  }
  if (o.ldr && o.fit_crf) {
    const auto& u = p.crf.params();
    double s = 0;
    for (size_t k = 0; k < u.size(); ++k) {
      double w = u[k] - (k < crf_init.size() ? crf_init[k] : u[k]);
      s += w * w;
    }
    loss.crf = o.w_crf * s / double(u.size());
    // 0.1 * sum relu(-dCRF): every increment is softplus > 0, so this term is 0 (kept for the record).
    if (want && grad_crf) {
      p.crf.backprop_values(gv, *grad_crf);
      for (size_t k = 0; k < u.size(); ++k)
        (*grad_crf)[k] += o.w_crf * 2 * (u[k] - (k < crf_init.size() ? crf_init[k] : u[k])) / double(u.size());
    }
  }
  return loss;
}

FitParams fit_parameters(const FitData& d, FitParams p, const FitOptions& o, FitReport& rep,
                         const std::vector<uint32_t>* pixels) {
  std::vector<uint32_t> all;
  if (pixels) {
    all = *pixels;
  } else {
    all.resize(d.size());
    std::iota(all.begin(), all.end(), 0u);
  }
  const size_t n = all.size();
  rep.object_pixels.assign(d.objects, 0);
  for (uint32_t i : all) rep.object_pixels[size_t(d.object[i])]++;
  const std::vector<double> crf_init = p.crf.params();
  rep.initial = fit_loss(d, p, crf_init, all, o, nullptr, nullptr);
  if (n == 0) {
    rep.final = rep.initial;
    rep.warnings.push_back("no training pixels: parameters stay at identity");
    return p;
  }
  const size_t B = std::min(o.batch, n);
  const int steps = o.steps_per_epoch > 0 ? o.steps_per_epoch : int((n + B - 1) / B);
  Pcg32 rng(o.seed, 0x5eed);
  std::vector<uint32_t> order = all;
  size_t cursor = n;  // forces a shuffle first
  double lr = o.learning_rate, lr_crf = o.crf_learning_rate;
  std::vector<double> go, gc, m1(p.object.size(), 0.0), v1(p.object.size(), 0.0), m2(crf_init.size(), 0.0),
      v2(crf_init.size(), 0.0);
  const bool adam = o.optimizer == "adam";
  int t = 0;
  for (int epoch = 0; epoch < o.epochs; ++epoch) {
    for (int s = 0; s < steps; ++s) {
      std::vector<uint32_t> batch;
      batch.reserve(B);
      while (batch.size() < B) {
        if (cursor >= n) {
          for (size_t i = n - 1; i > 0; --i) std::swap(order[i], order[rng.below(uint32_t(i + 1))]);
          cursor = 0;
        }
        size_t take = std::min(B - batch.size(), n - cursor);
        batch.insert(batch.end(), order.begin() + cursor, order.begin() + cursor + take);
        cursor += take;
      }
      LossParts lp = fit_loss(d, p, crf_init, batch, o, &go, &gc);
      bool finite = std::isfinite(lp.total());
      for (double x : go) finite = finite && std::isfinite(x);
      for (double x : gc) finite = finite && std::isfinite(x);
      if (!finite) {
        ++rep.skipped_steps;
        continue;
      }
      rep.loss_curve.push_back(lp.total());
      ++t;
      auto step = [&](std::vector<double>& x, const std::vector<double>& g, std::vector<double>& m,
                      std::vector<double>& v, double rate) {
        for (size_t k = 0; k < x.size() && k < g.size(); ++k) {
          if (adam) {
            m[k] = 0.9 * m[k] + 0.1 * g[k];
            v[k] = 0.999 * v[k] + 0.001 * g[k] * g[k];
            double mh = m[k] / (1 - std::pow(0.9, t)), vh = v[k] / (1 - std::pow(0.999, t));
            x[k] -= rate * mh / (std::sqrt(vh) + 1e-8);
          } else {
            x[k] -= rate * g[k];
          }
        }
      };
      step(p.object, go, m1, v1, lr);
      if (o.ldr && o.fit_crf) {
        std::vector<double> u = p.crf.params();
        step(u, gc, m2, v2, lr_crf);
        p.crf.set_params(u);
      }
      ++rep.steps;
    }
    if (epoch + 1 < o.epochs) {
      lr *= o.decay;
      lr_crf *= o.decay;
    }
  }
  rep.final = fit_loss(d, p, crf_init, all, o, nullptr, nullptr);
  if (rep.skipped_steps)
    rep.warnings.push_back(std::to_string(rep.skipped_steps) + " steps had a non-finite gradient and were skipped");
  return p;
}

std::vector<std::string> diagnose_fit(const FitData& d, const FitParams& p, const FitOptions& o,
                                      const std::vector<float>* mean_cos_view) {
  std::vector<std::string> w;
  const int L = int(d.levels.size());
  std::vector<size_t> count(d.objects, 0);
  std::vector<double> diffuse_signal(d.objects, 0), rough_signal(d.objects, 0), metal_signal(d.objects, 0);
  for (size_t i = 0; i < d.size(); ++i) {
    size_t ob = size_t(d.object[i]);
    count[ob]++;
    diffuse_signal[ob] += luminance(d.D[i]);
    float lo = 1e30f, hi = -1e30f;
    for (int l = 0; l < L; ++l) {
      float s = luminance(d.S0[i * L + l]) + luminance(d.S1[i * L + l]);
      lo = std::min(lo, s), hi = std::max(hi, s);
    }
    rough_signal[ob] += hi - lo;
    metal_signal[ob] += std::abs(luminance(d.D[i]) - luminance(d.S0[i * L + L - 1]));
  }
  for (size_t ob = 0; ob < d.objects; ++ob) {
    std::ostringstream s;
    if (count[ob] == 0) {
      s << "object " << ob << ": no training pixels; its parameters stay at identity (undetermined)";
      w.push_back(s.str());
      continue;
    }
    double dm = diffuse_signal[ob] / count[ob];
    if (dm < 1e-4) {
      s << "object " << ob << ": receives almost no light (mean D " << dm << "); albedo undetermined";
      w.push_back(s.str());
      continue;
    }
    bool spec = d.object_specular.empty() || d.object_specular[ob];
    if (spec && rough_signal[ob] / count[ob] < 1e-3 * dm) {
      s << "object " << ob << ": the cache barely changes with roughness; roughness undetermined";
      w.push_back(s.str());
    }
    if (mean_cos_view && ob < mean_cos_view->size() && (*mean_cos_view)[ob] < 0.25f) {
      std::ostringstream g;
      g << "object " << ob << ": seen only at grazing angles (mean n.v " << (*mean_cos_view)[ob]
        << "); its estimate is poorly constrained";
      w.push_back(g.str());
    }
  }
  if (o.ldr && o.fit_crf) {
    // CRF pieces that no pixel's exposure * L falls into are set only by the regulariser.
    const int K = p.crf.intervals();
    std::vector<std::array<size_t, 3>> hits(K, {0, 0, 0});
    for (size_t i = 0; i < d.size(); ++i) {
      for (int c = 0; c < 3; ++c) {
        float obs = d.observed[i][c];
        if (obs <= 0 || obs >= o.clamp) continue;
        float x = p.crf.inverse(c, obs);
        int k;
        float t;
        p.crf.locate(x, k, t);
        hits[k][c]++;
      }
    }
    int empty = 0;
    float lo = 1, hi = 0;
    for (int k = 0; k < K; ++k)
      if (hits[k][0] + hits[k][1] + hits[k][2] == 0) {
        ++empty;
        lo = std::min(lo, p.crf.knot(k));
        hi = std::max(hi, p.crf.knot(k + 1));
      }
    if (empty) {
      std::ostringstream s;
      s << "camera response: " << empty << " of " << K << " pieces have no unclamped samples (within x in [" << lo
        << ", " << hi << "]); there the curve follows its initial guess";
      w.push_back(s.str());
    }
  }
  return w;
}

}  // namespace iif::ipt
