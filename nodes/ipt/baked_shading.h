// How much of the light's colour the priors baked into the fused albedo, estimated by regression
// (docs/inverse-rendering.md, "The baked shading colour by regression").
//
// Single-view predictors leave a share b of the illumination's chromaticity in their albedo:
// a0 = a * chroma(E)^b, E the irradiance. In log ratios to green this is linear,
//   ln(a0_R / a0_G) = ln(a_R / a_G) + b ln(E_R / E_G)   (B likewise),
// and inside one object the true albedo does not follow the light, so the slope of the fused
// albedo's log chromaticity on the *predicted* irradiance's (the cache's D under the solved
// lighting), both taken relative to each object's mean, estimates b. The predicted irradiance is
// built from the solved emitters and the surface light field, not from the pixel's own albedo, so
// the two sides do not share the fused albedo's noise (session 13 regressed on image / albedo,
// whose sides do). Where the solved emitters' colour is off by a power p of the truth the slope
// reads b / p and dividing by chroma(D)^slope still removes what follows the light.
//
// The slope is only determined where the irradiance's colour varies inside objects (two lights of
// different colours); where it does not, the estimate says so and gives 0 (nothing taken out).
#pragma once
#include <string>
#include <vector>

#include "ipt/parameter_fit.h"

namespace iif::ipt {

struct BakedShadingOptions {
  double max_bake = 1.5;         // the slope is clamped to [0, max_bake]
  double min_spread = 0.03;      // rms within-object ln chroma of the irradiance needed (else undetermined)
  size_t min_object_pixels = 64; // objects with fewer fit pixels are left out of the regression
  double max_rel_error = 0.35;   // the slope's error (spread of the per-object slopes) / slope at most this
  double fixed = 0;              // > 0: take this exponent (a predictor's known bake, or an ablation); the
                                 // regression is still reported
};

struct BakedShading {
  double bake = 0;           // the exponent to take out (0 unless determined)
  bool determined = false;
  std::string why;           // when not determined
  double slope = 0;          // the pooled regression slope, before the clamp
  double slope_error = 0;    // its standard error from the per-object slopes' spread
  double spread = 0;         // rms within-object ln chroma of the irradiance over the pixels used
  size_t pixels = 0, objects = 0;
  std::vector<double> object_slope;  // per object (NaN where left out)
};

// Pixels with a black or non-finite albedo or irradiance are skipped.
BakedShading estimate_baked_shading(const FitData& d, const BakedShadingOptions& o);

}  // namespace iif::ipt
