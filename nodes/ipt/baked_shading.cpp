#include "ipt/baked_shading.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace iif::ipt {

namespace {

// ln(v_R / v_G), ln(v_B / v_G); false where a channel is not positive or not finite.
bool log_chroma(const Vec3f& v, double& r, double& b) {
  if (!(v.x > 0 && v.y > 0 && v.z > 0) || !std::isfinite(v.x + v.y + v.z)) return false;
  r = std::log(double(v.x) / v.y);
  b = std::log(double(v.z) / v.y);
  return true;
}

// One pixel's log chromas: x of the irradiance, y of the albedo, (R, B) each.
struct LogChromas {
  double x[2], y[2];
};

}  // namespace

BakedShading estimate_baked_shading(const FitData& d, const BakedShadingOptions& o) {
  BakedShading out;
  // Centred about each object's mean before the products (two passes), so that an albedo constant
  // within an object gives a slope of exactly 0.
  std::vector<LogChromas> lc(d.size());
  std::vector<uint8_t> valid(d.size(), 0);
  std::vector<double> n_obj(d.objects, 0), mean(4 * d.objects, 0);  // per object: x_R, x_B, y_R, y_B
  for (size_t i = 0; i < d.size(); ++i) {
    LogChromas& p = lc[i];
    valid[i] = log_chroma(d.D[i], p.x[0], p.x[1]) && log_chroma(d.albedo[i], p.y[0], p.y[1]);
    if (!valid[i]) continue;
    const size_t ob = size_t(d.object[i]);
    n_obj[ob] += 1;
    for (int c = 0; c < 2; ++c) {
      mean[4 * ob + c] += p.x[c];
      mean[4 * ob + 2 + c] += p.y[c];
    }
  }
  for (size_t ob = 0; ob < d.objects; ++ob)
    for (int k = 0; k < 4; ++k) mean[4 * ob + k] /= std::max(n_obj[ob], 1.0);
  std::vector<double> obj_Sxx(d.objects, 0), obj_Sxy(d.objects, 0), obj_Syy(d.objects, 0);
  for (size_t i = 0; i < d.size(); ++i) {
    if (!valid[i]) continue;
    const size_t ob = size_t(d.object[i]);
    for (int c = 0; c < 2; ++c) {
      const double dx = lc[i].x[c] - mean[4 * ob + c], dy = lc[i].y[c] - mean[4 * ob + 2 + c];
      obj_Sxx[ob] += dx * dx;
      obj_Sxy[ob] += dx * dy;
      obj_Syy[ob] += dy * dy;
    }
  }
  // Each object's slope weighed by its inverse variance, Sxx / sigma^2 with sigma^2 the residual
  // variance of its albedo's log chroma about its line: a textured object's own colour spread is
  // noise here, and would otherwise outweigh the plain walls that carry the signal.
  out.object_slope.assign(d.objects, std::numeric_limits<double>::quiet_NaN());
  double Sxx = 0, n = 0, w = 0, wb = 0;
  std::vector<std::pair<double, double>> slope_weight;  // per object used
  for (size_t ob = 0; ob < d.objects; ++ob) {
    if (n_obj[ob] < double(o.min_object_pixels) || !(obj_Sxx[ob] > 0)) continue;
    const double b = obj_Sxy[ob] / obj_Sxx[ob];
    const double sigma2 = std::max((obj_Syy[ob] - b * obj_Sxy[ob]) / (2 * n_obj[ob]), 1e-6);
    out.object_slope[ob] = b;
    slope_weight.push_back({b, obj_Sxx[ob] / sigma2});
    w += obj_Sxx[ob] / sigma2;
    wb += b * obj_Sxx[ob] / sigma2;
    Sxx += obj_Sxx[ob];
    n += n_obj[ob];
  }
  out.objects = slope_weight.size();
  out.pixels = size_t(n);
  out.spread = n > 0 ? std::sqrt(Sxx / (2 * n)) : 0;
  auto undetermined = [&](const std::string& why) {
    out.why = why;
    if (o.fixed > 0) {
      out.determined = true;
      out.bake = o.fixed;
    }
    return out;
  };
  if (out.objects < 2)
    return undetermined("fewer than two objects with " + std::to_string(o.min_object_pixels) + " fit pixels");
  out.slope = wb / w;
  // The per-object slopes' spread about the pooled one, weighted as the pooled slope weighs them,
  // over the effective number of objects: pixels inside one object are not independent samples.
  double w2 = 0, var = 0;
  for (const auto& [b, wt] : slope_weight) {
    w2 += wt * wt;
    var += wt * (b - out.slope) * (b - out.slope);
  }
  const double n_eff = w * w / w2;
  out.slope_error = std::sqrt(var / w / std::max(n_eff - 1, 1.0));
  std::ostringstream s;
  if (out.spread < o.min_spread) {
    s << "the irradiance's colour hardly varies inside objects (rms ln chroma " << out.spread << " < " << o.min_spread
      << ")";
    return undetermined(s.str());
  }
  if (out.slope > 0 && out.slope_error > o.max_rel_error * out.slope) {
    s << "the objects disagree on the slope (" << out.slope << " +- " << out.slope_error << ")";
    return undetermined(s.str());
  }
  out.determined = true;
  out.bake = o.fixed > 0 ? o.fixed : std::clamp(out.slope, 0.0, o.max_bake);
  return out;
}

}  // namespace iif::ipt
