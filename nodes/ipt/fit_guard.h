// Guards of the parameter fit: it must not make the fused materials worse.
//
// The per-object transforms can explain light the transport cache lacks (an emitter no view
// sees, a wrong lighting solve) as brighter or darker materials. Two checks, both per object:
//
// 1. Held-out validation. A deterministic part of the cache's pixels is kept out of the fit:
//    every `stride`-th view (views v with v % stride == stride / 2, so that the views
//    eval.render_metrics re-renders, every 8th from view 0, stay in the fit), or, for an object
//    that has fewer than `min_pixels` pixels in those views (or a scene with fewer than
//    2 x stride views), a seeded 1-in-`stride` subset of that object's pixels. After the fit, an
//    object keeps its fitted transform only where its held-out data loss (the fit's own data
//    term, under the fitted camera response) is below (1 - margin) x the loss with the identity
//    transform (the fused values); otherwise it reverts to the identity. The data loss of a pixel
//    depends only on its own object's transform and the camera response, so the verdicts are
//    independent of each other.
//    What it catches: a transform that does not carry over to other views or other parts of the
//    object (a lighting error that differs between views or across the object, overfitting).
//    What it cannot catch: a lighting error that is the same in every view. For a diffuse
//    surface a missing light that scales its irradiance uniformly is, to the cache, exactly an
//    albedo change; the plausibility warnings below are then the only signal.
//    Then per parameter group (roughness, metallic), for an object whose transform is kept: the
//    group's affine goes back to identity unless the kept transform's held-out loss is below
//    (1 - margin) x the loss of the same transform with that group at identity. The images
//    constrain roughness weakly (a diffuse-looking surface has the same pixels for most r), so
//    the fit moves it to absorb lighting error; without this test it made the fused roughness
//    worse on every Cycles room (docs/inverse-rendering.md, "The roughness guard").
//
// 2. Plausibility warnings: an albedo outside [0, 1] before the clamp (the transform wants more
//    light than an albedo can reflect, or less than none), and a change of an object's mean
//    roughness or metallic larger than the spread of its K candidates (candidate_spread).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "fusion/candidates.h"
#include "fusion/segments.h"
#include "ipt/parameter_fit.h"

namespace iif::ipt {

struct HoldoutOptions {
  int stride = 8;          // one view (or pixel) in stride is held out
  double margin = 0.02;    // keep a fit only below (1 - margin) x the fused held-out loss
  size_t min_pixels = 64;  // fewer held-out-view pixels than this: the object uses a pixel subset
  uint64_t seed = 0;       // of the pixel subsets
  // The per-group tests after an object's transform is kept (header comment).
  bool guard_roughness = true;
  bool guard_metallic = false;
};

enum class HoldoutMode : uint8_t { views, pixels };

struct HoldoutSplit {
  std::vector<uint32_t> train, held_out;  // indices into FitData, increasing
  std::vector<HoldoutMode> object_mode;   // per object
  std::vector<size_t> object_held_out;    // per object: held-out pixels
};

// The split of any list of observations, given each one's view and object (view empty: every
// object uses the pixel subset; the subset draws from the observation's index in the list).
// Shared by the fit's guard and the albedo refinement's (ipt/refine_guard.h).
HoldoutSplit split_holdout(const std::vector<uint32_t>& view, const std::vector<int32_t>& object, size_t objects,
                           const HoldoutOptions& o);
// Needs d.view (one entry per pixel) for the view split; without it every object uses pixels.
HoldoutSplit split_holdout(const FitData& d, const HoldoutOptions& o);

struct ObjectVerdict {
  size_t held_out_pixels = 0;
  double loss_fused = 0, loss_fitted = 0;  // mean held-out data loss (0 without held-out pixels)
  bool kept = false;                       // the fitted transform is kept
  // Per group tested (only for a kept transform): whether the group's fitted affine stays, and
  // the held-out loss without it. loss_final: the loss of what the object ends with.
  bool roughness_tested = false, roughness_kept = false;
  bool metallic_tested = false, metallic_kept = false;
  double loss_without_roughness = 0, loss_without_metallic = 0;
  double loss_final = 0;
};

// Per object: compare the held-out data loss of `fitted` with that of the identity transform
// (same camera response), and return fitted with the objects whose fit does not lower it by the
// margin set back to identity; then, for the kept ones, the roughness / metallic group tests that
// `ho` enables (only on objects whose r, m the fit moves, FitData::object_specular). Objects
// without held-out pixels are reverted (nothing shows that their fit helps). verdicts receives one
// entry per object.
FitParams guard_fit(const FitData& d, const FitParams& fitted, const HoldoutSplit& split, const FitOptions& fo,
                    const HoldoutOptions& ho, std::vector<ObjectVerdict>& verdicts);

// Per object: the spread (max - min over the K candidates) of candidate k's mean roughness and
// metallic over all the object's pixels in all views. known[o] = 0 where the object has no
// candidate pixels.
struct CandidateSpread {
  std::vector<float> roughness, metallic;
  std::vector<uint8_t> known;
};
// Throws std::invalid_argument when the candidates' and the segments' views disagree in number
// or size.
CandidateSpread candidate_spread(const Candidates& c, const Segments& s, size_t objects);

// "object 3 (floor)" or "object 3" without a name.
std::string object_label(size_t object, const std::vector<std::string>& names);

struct PlausibilityOptions {
  float albedo_tolerance = 0.01f;     // outside [-tol, 1 + tol] counts
  float albedo_fraction = 0.01f;      // warn above this fraction of an object's pixels
  float spread_floor = 0.01f;         // changes below this never warn (identical candidates)
};

// Warnings naming the objects whose fitted transform (before any revert) sends an albedo outside
// [0, 1] before the clamp, or moves the mean roughness / metallic over its pixels by more than the
// candidates' spread (spread may be null: that check is skipped). verdicts (optional, per object)
// adds whether the guard kept or reverted the transform; limited (optional, ipt/spread_limit.h)
// adds where the spread limit shrank the group to the spread.
struct SpreadLimited;
std::vector<std::string> plausibility_warnings(const FitData& d, const FitParams& fitted, const CandidateSpread* spread,
                                               const std::vector<std::string>& names,
                                               const std::vector<ObjectVerdict>* verdicts = nullptr,
                                               const PlausibilityOptions& o = {}, const SpreadLimited* limited = nullptr);

}  // namespace iif::ipt
