#include "ipt/emitter_tint.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

namespace iif::ipt {

Vec3f emitter_gain(double log_r, double log_b) {
  const Vec3f g(float(std::exp(log_r)), 1.0f, float(std::exp(log_b)));
  return g / luminance(g);
}

namespace {

// out.D, S0, S1 = d's moved by the gain on their emitters' part; out is otherwise a copy of d (only
// those three arrays are written, so a search reuses one copy for every trial).
void move_by_emitter_gain(const FitData& d, const Vec3f& gain, FitData& out) {
  if (d.D_e.size() != d.D.size() || d.S0_e.size() != d.S0.size() || d.S1_e.size() != d.S1.size())
    throw std::invalid_argument("with_emitter_gain: the fit data carry no emitters' part");
  const Vec3f extra = gain - Vec3f(1.0f);
  for (size_t i = 0; i < d.D.size(); ++i) out.D[i] = d.D[i] + extra * d.D_e[i];
  for (size_t i = 0; i < d.S0.size(); ++i) out.S0[i] = d.S0[i] + extra * d.S0_e[i];
  for (size_t i = 0; i < d.S1.size(); ++i) out.S1[i] = d.S1[i] + extra * d.S1_e[i];
}

// out.albedo = d's divided by the baked shading colour under out.D (that is, under the gain
// out.D was moved by).
void divide_by_baked_shading(const FitData& d, double bake, FitData& out) {
  if (bake == 0) {
    out.albedo = d.albedo;
    return;
  }
  for (size_t i = 0; i < d.albedo.size(); ++i) {
    const Vec3f c = clamped_chroma(out.D[i]);
    for (int k = 0; k < 3; ++k) out.albedo[i][k] = d.albedo[i][k] * float(std::pow(double(c[k]), -bake));
  }
}

}  // namespace

FitData with_emitter_gain(const FitData& d, const Vec3f& gain) {
  FitData out = d;
  move_by_emitter_gain(d, gain, out);
  return out;
}

FitData with_emitter_tint(const FitData& d, const Vec3f& gain, double bake) {
  FitData out = d;
  if (gain != Vec3f(1.0f)) move_by_emitter_gain(d, gain, out);  // at gain 1 out.D is d's already
  divide_by_baked_shading(d, bake, out);
  return out;
}

std::vector<Vec3f> object_debake(const FitData& tinted, double bake) {
  std::vector<Vec3f> log_sum(tinted.objects, Vec3f(0.0f));
  std::vector<size_t> count(tinted.objects, 0);
  if (bake != 0)
    for (size_t i = 0; i < tinted.size(); ++i) {
      const Vec3f c = clamped_chroma(tinted.D[i]);
      for (int k = 0; k < 3; ++k) log_sum[tinted.object[i]][k] += std::log(c[k]);
      ++count[tinted.object[i]];
    }
  std::vector<Vec3f> m(tinted.objects, Vec3f(1.0f));
  for (size_t ob = 0; ob < tinted.objects; ++ob)
    if (count[ob] > 0)
      for (int k = 0; k < 3; ++k) m[ob][k] = float(std::exp(-bake * log_sum[ob][k] / double(count[ob])));
  return m;
}

namespace {

// The held-out data loss of the fit under each gain tried, memoised by its log ratios.
class TintLoss {
 public:
  TintLoss(const FitData& d, const HoldoutSplit& split, const FitParams& init, const FitOptions& fit,
           const EmitterTintOptions& o)
      : d_(d), work_(d), split_(split), init_(init), fit_(fit) {
    fit_.fit_crf = false;  // the response would take up the colour (header comment)
    if (o.search_epochs > 0) fit_.epochs = o.search_epochs;
  }
  double operator()(double log_r, double log_b, double bake) {
    const auto key = std::make_tuple(std::lround(log_r * 1e6), std::lround(log_b * 1e6), std::lround(bake * 1e6));
    if (auto it = memo_.find(key); it != memo_.end()) return it->second;
    move_by_emitter_gain(d_, emitter_gain(log_r, log_b), work_);
    divide_by_baked_shading(d_, bake, work_);
    FitReport rep;
    const FitParams p = fit_parameters(work_, init_, fit_, rep, &split_.train);
    const double loss = fit_loss(work_, p, init_.crf.params(), split_.held_out, fit_, nullptr, nullptr).data;
    memo_[key] = loss;
    trials_.push_back({log_r, log_b, bake, loss});
    return loss;
  }
  std::vector<EmitterTintTrial> trials() const { return trials_; }

 private:
  const FitData& d_;
  FitData work_;  // d_ under the gain being tried
  const HoldoutSplit& split_;
  const FitParams& init_;
  FitOptions fit_;
  std::map<std::tuple<long, long, long>, double> memo_;
  std::vector<EmitterTintTrial> trials_;
};

// One axis of the search from x (loss fx): steps of `step` toward the side that descends until the
// loss rises or a bound of [lo, hi] is reached, then the vertex of the parabola through the last
// three equally spaced points. f(t) is the loss at t along the axis.
template <class F>
double line_search(F&& f, double x, double fx, double step, double lo, double hi, double& f_best) {
  double fp = x + step <= hi + 1e-9 ? f(x + step) : fx, fm = x - step >= lo - 1e-9 ? f(x - step) : fx;
  f_best = fx;
  if (fp >= fx && fm >= fx) {  // bracketed around x
    const double den = fp - 2 * fx + fm;
    if (!(den > 0)) return x;
    const double t = std::clamp(x + 0.5 * step * (fm - fp) / den, std::max(x - step, lo), std::min(x + step, hi));
    const double ft = f(t);
    if (ft < fx) f_best = ft;
    return ft < fx ? t : x;
  }
  const double dir = fp < fm ? 1.0 : -1.0;
  double prev = fx, cur = x + dir * step, fcur = std::min(fp, fm);
  for (;;) {
    const double next = cur + dir * step;
    if (next > hi + 1e-9 || next < lo - 1e-9) break;
    const double fnext = f(next);
    if (fnext >= fcur) {
      const double den = prev - 2 * fcur + fnext;
      if (den > 0) {
        const double t = cur + dir * 0.5 * step * (prev - fnext) / den;
        const double ft = f(t);
        if (ft < fcur) {
          f_best = ft;
          return t;
        }
      }
      break;
    }
    prev = fcur;
    cur = next;
    fcur = fnext;
  }
  f_best = fcur;
  return cur;
}

}  // namespace

EmitterTint search_emitter_tint(const FitData& d, const HoldoutSplit& split, const FitParams& init,
                                const FitOptions& fit, const EmitterTintOptions& o) {
  EmitterTint result;
  if (d.D_e.empty()) {
    result.why = "the transport cache keeps no emitters' part (set the cache's emitter_part = true)";
    return result;
  }
  if (split.held_out.empty() || split.train.empty()) {
    result.why = "no held-out pixels to choose the emitters' colour on";
    return result;
  }
  TintLoss loss(d, split, init, fit, o);
  // The gain's coordinate search at a fixed exponent, from (r, b): `rounds` passes over the two
  // axes with halving steps. Returns the loss at the (r, b) it leaves.
  auto search_gain = [&](double bake, double& r, double& b) {
    double f = loss(r, b, bake), step = o.step;
    for (int round = 0; round < o.rounds; ++round, step *= 0.5) {
      double fr = f;
      r = line_search([&](double t) { return loss(t, b, bake); }, r, f, step, -o.max_log, o.max_log, fr);
      f = fr;
      double fb = f;
      b = line_search([&](double t) { return loss(r, t, bake); }, b, f, step, -o.max_log, o.max_log, fb);
      f = fb;
    }
    return f;
  };
  result.loss_without = loss(0, 0, 0);
  double r = 0, b = 0, bake = 0, f = 0;
  if (o.max_bake <= 0) {
    f = search_gain(0, r, b);
  } else {
    // The exponent and the gain trade along a curved valley (a bluer light takes a larger bake),
    // so coordinate steps on the three axes stall in it; the exponent is searched on the profile
    // min over the gain of the loss instead, each gain search starting from the best one so far.
    std::map<long, std::pair<double, double>> gain_at;  // bake (x 1e6) -> its best (r, b)
    double best_f = result.loss_without, best_r = 0, best_b = 0;
    auto profile = [&](double k) {
      double rk = best_r, bk = best_b;
      const double fk = search_gain(k, rk, bk);
      gain_at[std::lround(k * 1e6)] = {rk, bk};
      if (fk < best_f) {
        best_f = fk;
        best_r = rk;
        best_b = bk;
      }
      return fk;
    };
    double fk = profile(0);
    bake = line_search(profile, 0.0, fk, o.bake_step, 0.0, o.max_bake, fk);
    std::tie(r, b) = gain_at.at(std::lround(bake * 1e6));
    f = fk;
  }
  result.trials = loss.trials();
  result.loss_with = f;
  if (!(f < (1 - o.margin) * result.loss_without)) {
    result.why = "no emitter colour lowers the held-out loss by " + std::to_string(100 * o.margin) + "% (" +
                 std::to_string(result.loss_without) + " -> " + std::to_string(f) + ")";
    result.loss_with = result.loss_without;
    return result;
  }
  result.gain = emitter_gain(r, b);
  result.bake = bake;
  result.applied = true;
  return result;
}

}  // namespace iif::ipt
