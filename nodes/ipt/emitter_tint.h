// The emitters' colour chosen by the parameter fit's held-out loss (docs/inverse-rendering.md,
// "The emitters' colour from the fit's held-out loss").
//
// An emitter whose pixels are all saturated (LDR) is measured only through the surfaces it
// lights, and the lighting solve reads those through the fused albedo; the albedo of single-view
// predictors carries the illumination's colour, so the solved emitters come out pulled toward
// grey and the fit, which takes the emitters as given, puts the colour back into the albedo. The
// transport cache keeps apart the light that came from emitters (D_e, S0_e, S1_e) from the light
// the surface light field measured, so a per-channel gain g on every emitter's radiance is
//   D(g) = D + (g - 1) D_e   (S0, S1 likewise)
// without a ray. Under the right g the fit's per-object transforms explain every view alike; under
// a wrong one they trade the colour between the directly and the indirectly lit parts of each
// object, which shows in the held-out views. So g is chosen by the held-out data loss of the fit
// on the training split, searched over the two chroma directions (log R/G and B/G gains; the
// gain's luminance stays 1: the brightness is the solve's, which the losses do not pin), with the
// camera response held at its initial curve during the search (a per-channel response gain is
// the same ambiguity and would absorb the colour). A gain that does not lower that loss by
// `margin` is not taken: the result then says why and the fit runs as without the search.
// Off by default (ipt.parameter_fit's emitter_tint): on the tune scenes the loss's minimum is not
// the emitters' true colour, because the priors' baked shading colour varies with the light within
// each object too — the very signal the search reads (measured in docs/inverse-rendering.md).
//
// The baked colour can be searched with the gain (max_bake > 0). A predictor that leaves a share
// b of the illumination's colour in its albedo gives a0 = a * chroma(E)^b, E the irradiance; each
// trial then also divides the base albedo by chroma(D)^b, D the cache's irradiance under the
// trial's gain, so that the colour which follows the light inside an object is taken out before
// the per-object transforms are fitted. Under the true (g, b) the transforms are the identity
// again; under b = 0 and a wrong g they are not. The per-pixel division exists only in the fit's
// data: the output field applies its transforms to the raw fused albedo, so the fit folds each
// object's mean division (object_debake) into its albedo matrix.
#pragma once
#include <string>
#include <vector>

#include "core/math.h"
#include "ipt/fit_guard.h"
#include "ipt/parameter_fit.h"

namespace iif::ipt {

struct EmitterTintOptions {
  double step = 0.15;       // first step of each axis, in ln gain
  double max_log = 0.7;     // |ln gain ratio| at most this per axis (x2)
  int rounds = 2;           // passes over the two axes
  double margin = 0.02;     // relative drop of the held-out loss a gain must bring (the guard's)
  int search_epochs = 0;    // epochs of each search fit (0: the fit's own)
  double max_bake = 0;      // the baked shading colour's exponent b is searched in [0, max_bake] (0: b = 0)
  double bake_step = 0.2;   // first step of b
};

struct EmitterTintTrial {
  double log_r = 0, log_b = 0;  // ln(g_R / g_G), ln(g_B / g_G)
  double bake = 0;              // b
  double held_out_loss = 0;
};

struct EmitterTint {
  Vec3f gain{1, 1, 1};  // applied to the emitters' part of the cache
  double bake = 0;      // the baked shading colour's exponent taken out of the base albedo
  bool applied = false;
  std::string why;      // when not applied
  double loss_without = 0, loss_with = 0;  // held-out data loss at gain 1 and at `gain`
  std::vector<EmitterTintTrial> trials;
};

// The gain of luminance 1 with the given log ratios to green.
Vec3f emitter_gain(double log_r, double log_b);

// d with its D, S0, S1 moved by the gain on their emitters' part (d.D_e etc. must be filled).
FitData with_emitter_gain(const FitData& d, const Vec3f& gain);

// with_emitter_gain, and the base albedo divided by clamped_chroma(D)^bake (core/math.h) under
// that gain (at gain (1, 1, 1) d need not carry the emitters' part).
FitData with_emitter_tint(const FitData& d, const Vec3f& gain, double bake);

// Per object of `tinted` (with_emitter_tint's output), the geometric mean over its pixels of
// clamped_chroma(D)^-bake: the division its fitted albedo matrix must carry to act on the raw
// fused albedo (A' = A diag(m)). (1, 1, 1) for an object without pixels or at bake 0.
std::vector<Vec3f> object_debake(const FitData& tinted, double bake);

// The search (header comment). d must carry the emitters' part (d.D_e non-empty) and the split
// held-out pixels; init is the fit's start (identity transforms, the initial response).
EmitterTint search_emitter_tint(const FitData& d, const HoldoutSplit& split, const FitParams& init,
                                const FitOptions& fit, const EmitterTintOptions& o);

}  // namespace iif::ipt
