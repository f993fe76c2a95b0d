// Simulated single-view material priors: K candidate (albedo, roughness, metallic)
// decompositions per view that stand in for a diffusion estimator such as RGB<->X, which
// cannot run here. Each candidate starts from the ground truth and receives the estimator's
// documented failure modes, each behind its own parameter (docs/synthetic-data.md):
//
//  1. colour/scale error per (view, object, sample): a log-normal overall gain, per-channel
//     log gains and an additive offset (the reflectance-lighting ambiguity);
//  2. baked shading and shadows: albedo x shading^gamma, gamma ~ U(0, shading_max) per
//     (view, sample), where shading = luminance(HDR) / luminance(albedo), median-normalised;
//  3. a smooth low-frequency multiplicative tint across the image, per (view, sample);
//  4. per-pixel Gaussian noise;
//  5. outliers per (view, object, sample) with probability outlier_prob: a flat random
//     colour, a wrong hue (rotation about the grey axis), or a missing pattern (the object's
//     mean colour);
//  6. roughness / metallic: per-object gain and bias, per-pixel noise, and for metallic an
//     occasional per-object flip;
//  7. view-level errors, seeded by (seed, view, object) and SHARED by the K samples of a view
//     (a diffusion estimator's samples all come from the one input image, so what it misreads
//     in that image it misreads in every sample; another view misreads differently):
//     a. a per-(view, object) colour / scale error,
//     b. baked view-dependent highlights: on glossy surfaces, the part of the view's shading
//        above its local per-object mean (specular highlights, reflections) read as albedo,
//     c. hallucinated / misplaced detail: an image-space band-limited luminance pattern and a
//        smooth displacement of the texture by a few pixels, both in image coordinates (so
//        they disagree between views in 3D),
//     d. a smooth per-view tint,
//     e. a per-view share of the baked shading exponent;
//     each optionally perturbed per sample by `view_sample_jitter`.
//  8. errors outside the per-object affine model or off the truth's centre (synth/prior_hard.h;
//     all 0 by default, switched on by the medium and hard rungs of preset()):
//     a. a per-material colour / scale bias seeded by (seed, object) only, shared by every view,
//     b. coloured baked shading: the HDR's chromaticity relative to the albedo (the light's hue,
//        the colour of the shadows) raised to a per-view exponent,
//     c. bleeding across object boundaries: a mask-blind blur in a band along every boundary,
//     d. a per-(view, object) non-linear tone curve (gamma and S-curve per channel),
//     e. a per-view coloured band-limited multiplicative field (low-frequency spatial error),
//     f. roughness / metallic confusion: a glossy dielectric read as metal and the reverse.
// Everything is seeded by (seed, view, sample, object), so candidates are reproducible.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"

namespace iif::synth {

struct PriorSimOptions {
  int K = 16;
  uint64_t seed = 0;
  // 1. per-object colour / scale error
  float scale_sigma = 0.35f;     // std of the log of the overall gain (+ view_scale_sigma 0.35: 0.5 in all)
  float channel_sigma = 0.07f;   // std of the per-channel log gains (+ view_channel_sigma 0.07)
  float offset_sigma = 0.04f;    // std of the additive per-channel offset
  // 2. baked shading
  float shading_max = 0.15f;     // gamma ~ U(0, shading_max) per sample (+ view_shading_max); 0 disables
  // 3. low-frequency tint
  float tint_sigma = 0.03f;      // std of the log gain at each of tint_grid^2 control points (+ view tint)
  int tint_grid = 3;
  // 4. per-pixel noise
  float noise_sigma = 0.01f;
  // 5. outliers
  float outlier_prob = 0.06f;
  // 6. roughness / metallic
  float rough_scale_sigma = 0.2f, rough_bias_sigma = 0.12f, rough_noise_sigma = 0.02f;
  float metal_bias_sigma = 0.08f, metal_noise_sigma = 0.02f, metal_flip_prob = 0.05f;
  // 7. view-level errors shared by the K samples of a view (0 disables each). Defaults: the
  //    calibration of docs/synthetic-data.md ("View-level errors")
  float view_shading_max = 0.25f;    // baked shading exponent gamma_v ~ U(0, max) per view, added to
                                     // the per-sample gamma (how much shading the image misleads into albedo)
  float view_scale_sigma = 0.35f;    // a. std of the log overall gain per (view, object)
  float view_channel_sigma = 0.07f;  //    std of the per-channel log gains per (view, object)
  float highlight_bake = 1.0f;       // b. fraction of the view's highlights baked into albedo
  float highlight_roughness = 0.4f;  //    glossiness weight 1 - r / this (0 at and above it)
  int highlight_radius = 6;          //    box radius (px) of the local per-object shading mean
  float detail_sigma = 0.025f;       // c. std of the log gain of the image-space detail pattern
  float detail_period = 4.0f;        //    its feature size in pixels (two octaves: p and p/2)
  float warp_px = 0.0f;              //    std of the texture displacement in pixels (off: see docs)
  float warp_period = 24.0f;         //    feature size of the displacement field in pixels
  float view_tint_sigma = 0.05f;     // d. std of the per-view log tint at each control point
  int view_tint_grid = 3;
  float view_sample_jitter = 0.25f;  // per-sample perturbation of every view-level effect (relative)
  // Multi-modal samples: per (view, object, sample), the probability that the sample reads the
  // object right, i.e. without the view-level image effects b-d and the view's part of the baked
  // shading (its per-sample errors stay). 0 (default): every sample inherits the view's errors.
  float view_faithful_prob = 0.0f;
  // 8. harder errors (0 disables each; all 0 = the easy rung = the calibrated defaults above)
  float material_scale_sigma = 0.0f;    // a. std of the log overall gain per object (every view, every sample)
  float material_channel_sigma = 0.0f;  //    std of its per-channel log gains
  float colour_shading = 0.0f;          // b. exponent of the chroma field, x U(0.5, 1.5) per view
  int bleed_px = 0;                     // c. radius (px) of the boundary band and of its mask-blind blur
  float tone_sigma = 0.0f;              // d. std of log gamma and of the S-curve strength per (view, object)
  float lowfreq_sigma = 0.0f;           // e. std of the log gain of the per-view coloured field
  float lowfreq_period = 32.0f;         //    its feature size in pixels
  float gloss_metal_confusion = 0.0f;   // f. per (view, object) probability that glossy dielectric <-> metal flips

  // The difficulty ladder: "easy" = the defaults above (bit-identical candidates), "medium" and
  // "hard" add the section-8 errors (values and calibration: docs/synthetic-data.md).
  // Throws std::invalid_argument naming the three for any other name.
  static PriorSimOptions preset(const std::string& difficulty);
  static const char* const kDifficulties[3];  // the names preset() takes, in order

  // Every effect off: candidates are the quantised ground truth.
  static PriorSimOptions none();
  // The defaults before the view-level errors (every error independent per sample), kept to
  // reproduce the earlier tables of docs/results.md.
  static PriorSimOptions per_sample_defaults();
};

// The tunable fields of PriorSimOptions by name (the node's `prior_<name>` params, the
// calibration bench and `iif scene priors --set name=value`), K and seed excluded.
struct PriorOptionField {
  const char* name;
  float* f = nullptr;  // exactly one of f / i is set
  int* i = nullptr;
  const char* help;
};
std::vector<PriorOptionField> prior_option_fields(PriorSimOptions& options);
// The rung `rung` with every tunable field of `asked` that differs from the easy default
// (PriorSimOptions{}) in its place, the rest kept: how synth.make_scene combines prior_difficulty
// with its prior_* params, so that a param left at (or set to) its default keeps the rung's value.
// K and seed are not tunable fields: they stay the rung's.
PriorSimOptions rung_with_overrides(PriorSimOptions rung, PriorSimOptions asked);
// Sets one field from text; false when `name` is unknown. Throws std::invalid_argument for a
// value that does not parse.
bool set_prior_option(PriorSimOptions& options, const std::string& name, const std::string& value);

// One view's ground truth and the per-pixel object ids the simulator works with.
struct PriorViewInput {
  int view_index = 0;
  const Image* albedo = nullptr;     // linear RGB
  const Image* roughness = nullptr;  // 1 channel
  const Image* metallic = nullptr;   // 1 channel
  const Image* shading = nullptr;    // optional, 1 channel (see shading_from_hdr); null = no baking
  const Image* shading_chroma = nullptr;  // optional, 3 channels (shading_chroma_from_hdr); null = no colour baking
  const std::vector<int32_t>* object_index = nullptr;  // per pixel, -1 background
};

struct PriorCandidate {
  ImageU8 albedo;     // 3 channels, linear-coded bytes (no gamma)
  ImageU8 roughness;  // 1 channel
  ImageU8 metallic;   // 1 channel
};

std::vector<PriorCandidate> simulate_priors(const PriorViewInput& in, const PriorSimOptions& options);

// Diffuse-shading proxy luminance(hdr) / luminance(albedo), divided by its median over the
// valid pixels and clamped to [0.05, 4]; pixels in `exclude` (e.g. emitters) are set to 1.
// With object ids and radius > 0, a (2r+1)^2 box filter restricted to pixels of the same
// object smooths the path tracer's Monte-Carlo noise out of the shading, so that what gets
// baked in is shading and shadows, not render noise.
Image shading_from_hdr(const Image& hdr, const Image& albedo, const std::vector<uint8_t>* exclude = nullptr,
                       const std::vector<int32_t>* object_index = nullptr, int radius = 0);

}  // namespace iif::synth
