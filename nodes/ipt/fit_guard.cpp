#include "ipt/fit_guard.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "ipt/spread_limit.h"

namespace iif::ipt {

namespace {

// splitmix64: a seeded, order-free draw per pixel index (the subset does not depend on threads
// or on the other objects' pixels).
uint64_t mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

bool in_pixel_subset(uint32_t index, const HoldoutOptions& o) {
  return mix(o.seed * 0x2545f4914f6cdd1dull + index) % uint64_t(o.stride) == 0;
}

}  // namespace

HoldoutSplit split_holdout(const std::vector<uint32_t>& view, const std::vector<int32_t>& object, size_t objects,
                           const HoldoutOptions& o) {
  if (o.stride < 2) throw std::invalid_argument("holdout stride must be at least 2, got " + std::to_string(o.stride));
  const size_t n = object.size();
  HoldoutSplit s;
  s.object_mode.assign(objects, HoldoutMode::pixels);
  s.object_held_out.assign(objects, 0);
  const bool have_views = view.size() == n;
  std::set<uint32_t> views;
  if (have_views) views.insert(view.begin(), view.end());
  // Views split only where there are enough views that held-out ones exist on both sides.
  const bool by_views = have_views && views.size() >= 2 * size_t(o.stride);
  auto view_held = [&](size_t i) { return int(view[i] % uint32_t(o.stride)) == o.stride / 2; };
  if (by_views) {
    std::vector<size_t> in_held_views(objects, 0);
    for (size_t i = 0; i < n; ++i)
      if (view_held(i)) in_held_views[size_t(object[i])]++;
    for (size_t ob = 0; ob < objects; ++ob)
      if (in_held_views[ob] >= std::max<size_t>(1, o.min_pixels)) s.object_mode[ob] = HoldoutMode::views;
  }
  for (size_t i = 0; i < n; ++i) {
    const size_t ob = size_t(object[i]);
    const bool held = s.object_mode[ob] == HoldoutMode::views ? view_held(i) : in_pixel_subset(uint32_t(i), o);
    (held ? s.held_out : s.train).push_back(uint32_t(i));
    if (held) s.object_held_out[ob]++;
  }
  return s;
}

HoldoutSplit split_holdout(const FitData& d, const HoldoutOptions& o) {
  return split_holdout(d.view, d.object, d.objects, o);
}

FitParams guard_fit(const FitData& d, const FitParams& fitted, const HoldoutSplit& split, const FitOptions& fo,
                    const HoldoutOptions& ho, std::vector<ObjectVerdict>& verdicts) {
  std::vector<std::vector<uint32_t>> per_object(d.objects);
  for (uint32_t i : split.held_out) per_object[size_t(d.object[i])].push_back(i);
  // The fused values under the same (fitted) camera response: the verdict is about the
  // object's transform, not the response, which all objects share.
  FitParams fused = FitParams::identity(d.objects, fitted.crf);
  FitOptions o = fo;
  o.fit_crf = false;  // the loss's CRF regulariser is not part of the comparison
  FitParams out = fitted;
  const double keep_below = 1 - ho.margin;
  verdicts.assign(d.objects, {});
  for (size_t ob = 0; ob < d.objects; ++ob) {
    ObjectVerdict& v = verdicts[ob];
    double* mine = &out.object[ob * kObjectParams];
    const double* identity = &fused.object[ob * kObjectParams];
    auto held_out_loss = [&] { return fit_loss(d, out, {}, per_object[ob], o, nullptr, nullptr).data; };
    v.held_out_pixels = per_object[ob].size();
    if (!per_object[ob].empty()) {
      v.loss_fused = fit_loss(d, fused, {}, per_object[ob], o, nullptr, nullptr).data;
      v.loss_fitted = held_out_loss();
      v.kept = v.loss_fitted < keep_below * v.loss_fused;
    }
    if (!v.kept) {
      std::copy_n(identity, kObjectParams, mine);
      v.loss_final = v.loss_fused;
      continue;
    }
    v.loss_final = v.loss_fitted;
    const bool moves_rm = d.object_specular.empty() || d.object_specular[ob];
    // Group g's two affine parameters start at `first` (12: roughness, 14: metallic).
    auto test_group = [&](int first, bool& tested, bool& kept, double& loss_without) {
      tested = true;
      const double a = mine[first], b = mine[first + 1];
      mine[first] = identity[first], mine[first + 1] = identity[first + 1];
      loss_without = held_out_loss();
      kept = v.loss_final < keep_below * loss_without;
      if (kept) mine[first] = a, mine[first + 1] = b;
      else v.loss_final = loss_without;
    };
    if (moves_rm && ho.guard_roughness) test_group(12, v.roughness_tested, v.roughness_kept, v.loss_without_roughness);
    if (moves_rm && ho.guard_metallic) test_group(14, v.metallic_tested, v.metallic_kept, v.loss_without_metallic);
  }
  return out;
}

CandidateSpread candidate_spread(const Candidates& c, const Segments& s, size_t objects) {
  check_segment_maps(c, s, "candidate spread");
  const size_t K = size_t(std::max(c.K, 0));
  // sums[(o * K + k) * 2 + {0: roughness, 1: metallic}], counts per object
  std::vector<double> sums(objects * K * 2, 0.0);
  std::vector<size_t> count(objects, 0);
  for (size_t v = 0; v < c.views.size(); ++v) {
    const auto& cv = c.views[v];
    const auto& seg = s.pixel_segment[v];
    for (int y = 0; y < cv.height; ++y)
      for (int x = 0; x < cv.width; ++x) {
        const int32_t si = seg[size_t(y) * cv.width + x];
        if (si < 0 || size_t(si) >= s.segments.size()) continue;
        const int32_t ob = s.segments[size_t(si)].object;
        if (ob < 0 || size_t(ob) >= objects) continue;
        count[size_t(ob)]++;
        for (size_t k = 0; k < K; ++k) {
          const uint8_t* px = c.pixel(v, int(k), x, y);
          sums[(size_t(ob) * K + k) * 2] += Candidates::decode(px[3]);
          sums[(size_t(ob) * K + k) * 2 + 1] += Candidates::decode(px[4]);
        }
      }
  }
  CandidateSpread out;
  out.roughness.assign(objects, 0.0f);
  out.metallic.assign(objects, 0.0f);
  out.known.assign(objects, 0);
  for (size_t ob = 0; ob < objects; ++ob) {
    if (count[ob] == 0 || K == 0) continue;
    out.known[ob] = 1;
    for (int ch = 0; ch < 2; ++ch) {
      double lo = 1e30, hi = -1e30;
      for (size_t k = 0; k < K; ++k) {
        const double mean = sums[(ob * K + k) * 2 + ch] / double(count[ob]);
        lo = std::min(lo, mean), hi = std::max(hi, mean);
      }
      (ch == 0 ? out.roughness : out.metallic)[ob] = float(hi - lo);
    }
  }
  return out;
}

std::string object_label(size_t object, const std::vector<std::string>& names) {
  std::string s = "object " + std::to_string(object);
  if (object < names.size() && !names[object].empty()) s += " (" + names[object] + ")";
  return s;
}

std::vector<std::string> plausibility_warnings(const FitData& d, const FitParams& fitted, const CandidateSpread* spread,
                                               const std::vector<std::string>& names,
                                               const std::vector<ObjectVerdict>* verdicts,
                                               const PlausibilityOptions& po, const SpreadLimited* limited) {
  const size_t n_obj = d.objects;
  std::vector<size_t> count(n_obj, 0), outside(n_obj, 0);
  std::vector<double> lo(n_obj, 1e30), hi(n_obj, -1e30), dr, dm;
  mean_material_change(d, fitted, dr, dm);
  for (size_t i = 0; i < d.size(); ++i) {
    const size_t ob = size_t(d.object[i]);
    const double* t = &fitted.object[ob * kObjectParams];
    const Vec3f& a0 = d.albedo[i];
    bool out_of_range = false;
    for (int c = 0; c < 3; ++c) {
      const double z = t[3 * c] * a0.x + t[3 * c + 1] * a0.y + t[3 * c + 2] * a0.z + t[9 + c];
      lo[ob] = std::min(lo[ob], z), hi[ob] = std::max(hi[ob], z);
      out_of_range |= z < -po.albedo_tolerance || z > 1 + po.albedo_tolerance;
    }
    outside[ob] += out_of_range;
    count[ob]++;
  }
  std::vector<std::string> w;
  for (size_t ob = 0; ob < n_obj; ++ob) {
    if (count[ob] == 0) continue;
    const std::string label = object_label(ob, names);
    const std::string verdict =
        verdicts && ob < verdicts->size() ? ((*verdicts)[ob].kept ? " (fit kept)" : " (fit reverted)") : "";
    const double frac = double(outside[ob]) / double(count[ob]);
    if (frac > po.albedo_fraction) {
      std::ostringstream s;
      s << label << ": the fitted albedo transform leaves [0, 1] before the clamp at " << int(std::round(100 * frac))
        << "% of its pixels (range " << lo[ob] << " to " << hi[ob]
        << "); the fit wants light the transport cache does not have, or has light that is not there" << verdict;
      w.push_back(s.str());
    }
    if (!spread || ob >= spread->known.size() || !spread->known[ob]) continue;
    const double mean_dr = dr[ob], mean_dm = dm[ob];
    const double sr = std::max(double(spread->roughness[ob]), double(po.spread_floor));
    const double sm = std::max(double(spread->metallic[ob]), double(po.spread_floor));
    // A kept transform may still have had its roughness / metallic set back by the group tests.
    auto group_verdict = [&](bool ObjectVerdict::*tested, bool ObjectVerdict::*kept, const char* what) {
      if (!verdicts || ob >= verdicts->size() || !((*verdicts)[ob].*tested) || (*verdicts)[ob].*kept) return verdict;
      return std::string(" (fit kept, its ") + what + " set back to the fused values)";
    };
    auto limit_note = [&](const std::vector<uint8_t> SpreadLimited::*group) {
      const bool shrunk = limited && ob < (limited->*group).size() && (limited->*group)[ob];
      return std::string(shrunk ? "; limited to the candidates' spread" : "");
    };
    if (std::abs(mean_dr) > sr) {
      std::ostringstream s;
      s << label << ": the fit moves its mean roughness by " << mean_dr << ", more than the spread of its candidates ("
        << spread->roughness[ob] << ")"
        << group_verdict(&ObjectVerdict::roughness_tested, &ObjectVerdict::roughness_kept, "roughness")
        << limit_note(&SpreadLimited::roughness);
      w.push_back(s.str());
    }
    if (std::abs(mean_dm) > sm) {
      std::ostringstream s;
      s << label << ": the fit moves its mean metallic by " << mean_dm << ", more than the spread of its candidates ("
        << spread->metallic[ob] << ")"
        << group_verdict(&ObjectVerdict::metallic_tested, &ObjectVerdict::metallic_kept, "metallic")
        << limit_note(&SpreadLimited::metallic);
      w.push_back(s.str());
    }
  }
  return w;
}

}  // namespace iif::ipt
