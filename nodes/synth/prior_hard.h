// The error modes of the medium and hard prior rungs (PriorSimOptions section 8,
// PriorSimOptions::preset, docs/synthetic-data.md "Difficulty ladder"): errors that a
// per-object affine map cannot undo or that are not centred on the truth, as a real
// single-view estimator's are. simulate_priors (synth/priors.cpp) calls these; each is a pure
// function of its arguments and seeds, so switching one effect on never changes another's draws.
#pragma once
#include <cstdint>
#include <vector>

#include "core/image.h"
#include "core/math.h"
#include "synth/priors.h"

namespace iif::synth {

// Random-stream tags of the section-8 effects (after priors.cpp's tags 1-14).
enum HardStream : uint64_t {
  kMaterialBias = 21,
  kTone = 22,
  kSampleTone = 23,
  kColourShading = 24,
  kLowFreq = 25,
  kSampleLowFreq = 26,
  kConfusion = 27,
};

// 8a. The per-channel log gain by which this estimator misreads `object`'s material: seeded by
// (seed, object) only, so every view and every sample shares it (a wood too red everywhere).
Vec3f material_log_bias(const PriorSimOptions& o, int32_t object);

// 8d. A per-channel tone curve outside the affine model: x -> y = x^gamma, then the S-curve
// y + s y (1 - y) (2 y - 1) (monotonic for |s| <= 0.9, fixed at 0, 1/2 and 1), on x clamped
// to [0, 1].
struct ToneCurve {
  Vec3f gamma{1.0f};
  Vec3f s{0.0f};
  Vec3f apply(const Vec3f& c) const;
};
// Per (view, object), shared by the view's samples, perturbed per sample by
// view_sample_jitter: log gamma and s are N(0, tone_sigma) (80 % shared by the channels).
ToneCurve draw_tone_curve(const PriorSimOptions& o, int view, int sample, int32_t object);

// 8b. The HDR's chromaticity relative to the albedo: per channel hdr / albedo, divided by its
// luminance (so the light's colour with unit luminance; exposure cancels), clamped to
// [0.2, 5], pixels in `exclude` (emitters) set to 1, then with object ids and radius > 0 a box
// filter within each object (render noise is not baked; as shading_from_hdr).
Image shading_chroma_from_hdr(const Image& hdr, const Image& albedo, const std::vector<uint8_t>* exclude,
                              const std::vector<int32_t>* object_index, int radius);
// The view's exponent of the chroma field: colour_shading x U(0.5, 1.5), seeded by the view.
float view_colour_shading(const PriorSimOptions& o, int view);

// 8c. Bleeding across object boundaries: every pixel with a pixel of another object (or the
// background) within `radius` (Chebyshev distance) takes the mask-blind box mean of radius
// `radius` of `image`; pixels farther from every boundary keep their value.
void bleed_across_objects(Image& image, const std::vector<int32_t>& object_index, int radius);

// 8f. Whether the view reads `object` with its metallic flipped: only a glossy dielectric
// (mean roughness below highlight_roughness, mean metallic < 0.5) or a metal (mean metallic
// >= 0.5), each with probability gloss_metal_confusion per (view, object).
bool confuses_gloss_and_metal(const PriorSimOptions& o, int view, int32_t object, float mean_roughness,
                              float mean_metallic);

}  // namespace iif::synth
