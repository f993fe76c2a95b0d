// The fit's roughness and metallic held to what the candidates disagree on (docs/method.md §8.4;
// docs/inverse-rendering.md, "The candidates' spread as a limit").
//
// The held-out guard (ipt/fit_guard.h) keeps a fit that lowers the held-out views' error, and a
// lighting error that is the same in every view lowers it in all of them alike: a floor made
// glossier to stand in for light the solve put in the wrong place passes the guard. The K
// candidates are independent of the lighting; where the fit moves an object's mean roughness
// (metallic) by more than their spread (max - min of the candidates' per-object means), every
// predictor disagrees with it, and the move is shrunk toward the fused values until its mean change
// is that spread: the affine (s, t) of the group becomes (1 + l (s - 1), l t), l in [0, 1] the
// largest at which |mean change| <= spread (bisection; the per-pixel clamp of r to [0.02, 1] and m
// to [0, 1] is applied as in the fit).
#pragma once
#include <vector>

#include "ipt/fit_guard.h"
#include "ipt/parameter_fit.h"

namespace iif::ipt {

// Per object, the mean over its pixels of (transformed - base) roughness and metallic under p; 0
// for objects whose r, m the fit does not move (FitData::object_specular) or without pixels.
void mean_material_change(const FitData& d, const FitParams& p, std::vector<double>& dr, std::vector<double>& dm);

struct SpreadLimitOptions {
  bool roughness = true;
  // Off: on the demo's hard rung (tune) it costs metallic_l2 0.0054 -> 0.0136. There the
  // candidates' glossy/metal flips leave every candidate wrong on some objects, and the fit's
  // metallic prior (w_metallic) is what sets them right (docs/inverse-rendering.md).
  bool metallic = false;
};

struct SpreadLimited {
  std::vector<uint8_t> roughness, metallic;  // per object: 1 where that group was shrunk to the spread
  size_t roughness_objects() const;
  size_t metallic_objects() const;
};

// p with each group shrunk where its mean change exceeds the spread, floored at spread_floor (the
// plausibility warning's, PlausibilityOptions: the limit acts exactly where the warning fires);
// objects the spread does not know are left as they are; limited (optional) receives which.
FitParams limit_to_candidate_spread(const FitData& d, const FitParams& p, const CandidateSpread& spread,
                                    const SpreadLimitOptions& o, float spread_floor,
                                    SpreadLimited* limited = nullptr);

}  // namespace iif::ipt
