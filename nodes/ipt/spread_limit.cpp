#include "ipt/spread_limit.h"

#include <algorithm>
#include <cmath>

namespace iif::ipt {

namespace {

bool moves_material(const FitData& d, size_t ob) { return d.object_specular.empty() || d.object_specular[ob]; }

// The mean change of one group (offset 12: roughness, 14: metallic) of one object's pixels when the
// group's affine is (1 + l (s - 1), l t).
double mean_change(const FitData& d, const std::vector<uint32_t>& pixels, const double* t, int offset, double l) {
  const double s = 1 + l * (t[offset] - 1), b = l * t[offset + 1];
  const double lo = offset == 12 ? kMinRoughness : 0.0;  // the fit's clamps (apply_object_transform)
  double sum = 0;
  for (uint32_t i : pixels) {
    const double x0 = offset == 12 ? d.roughness[i] : d.metallic[i];
    sum += std::clamp(s * x0 + b, lo, 1.0) - x0;
  }
  return pixels.empty() ? 0 : sum / double(pixels.size());
}

}  // namespace

void mean_material_change(const FitData& d, const FitParams& p, std::vector<double>& dr, std::vector<double>& dm) {
  dr.assign(d.objects, 0);
  dm.assign(d.objects, 0);
  std::vector<size_t> count(d.objects, 0);
  for (size_t i = 0; i < d.size(); ++i) {
    const size_t ob = size_t(d.object[i]);
    ++count[ob];
    if (!moves_material(d, ob)) continue;  // the fit moves r and m only there (as fit_loss)
    Vec3f a;
    float r, m;
    apply_object_transform(&p.object[ob * kObjectParams], d.albedo[i], d.roughness[i], d.metallic[i], a, r, m);
    dr[ob] += double(r) - d.roughness[i];
    dm[ob] += double(m) - d.metallic[i];
  }
  for (size_t ob = 0; ob < d.objects; ++ob)
    if (count[ob] > 0) {
      dr[ob] /= double(count[ob]);
      dm[ob] /= double(count[ob]);
    }
}

size_t SpreadLimited::roughness_objects() const { return size_t(std::count(roughness.begin(), roughness.end(), 1)); }
size_t SpreadLimited::metallic_objects() const { return size_t(std::count(metallic.begin(), metallic.end(), 1)); }

FitParams limit_to_candidate_spread(const FitData& d, const FitParams& p, const CandidateSpread& spread,
                                    const SpreadLimitOptions& o, float spread_floor, SpreadLimited* limited) {
  FitParams out = p;
  SpreadLimited flags;
  flags.roughness.assign(d.objects, 0);
  flags.metallic.assign(d.objects, 0);
  std::vector<double> dr, dm;
  mean_material_change(d, p, dr, dm);
  std::vector<std::vector<uint32_t>> pixels(d.objects);
  for (size_t i = 0; i < d.size(); ++i) pixels[size_t(d.object[i])].push_back(uint32_t(i));
  for (size_t ob = 0; ob < d.objects; ++ob) {
    if (ob >= spread.known.size() || !spread.known[ob] || !moves_material(d, ob)) continue;
    double* t = &out.object[ob * kObjectParams];
    for (const auto& [on, offset, change, group_spread, flag] :
         {std::make_tuple(o.roughness, 12, dr[ob], spread.roughness[ob], &flags.roughness[ob]),
          std::make_tuple(o.metallic, 14, dm[ob], spread.metallic[ob], &flags.metallic[ob])}) {
      const double limit = std::max(double(group_spread), double(spread_floor));
      if (!on || !(std::abs(change) > limit)) continue;
      double lo = 0, hi = 1;  // |mean change| <= limit at lo (0 at l = 0), > limit at hi
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        (std::abs(mean_change(d, pixels[ob], t, offset, mid)) <= limit ? lo : hi) = mid;
      }
      t[offset] = 1 + lo * (t[offset] - 1);
      t[offset + 1] = lo * t[offset + 1];
      *flag = 1;
    }
  }
  if (limited) *limited = std::move(flags);
  return out;
}

}  // namespace iif::ipt
