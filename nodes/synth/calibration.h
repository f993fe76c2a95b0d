// Scores that calibrate the prior simulator against the paper's numbers (docs/method.md §11.6):
// PSNR of a raw candidate against the ground-truth albedo, and PSNR after a per-object
// least-squares affine fit of the candidate to the ground truth (the protocol of the ablation
// tables). Both quantise to 8 bits first, as the evaluation protocol does.
#pragma once
#include <cstdint>
#include <vector>

#include "core/image.h"

namespace iif::synth {

// Whole-frame PSNR (data range 1) between two images of equal size and channel count,
// both quantised to 8 bits.
double psnr8(const Image& prediction, const Image& truth);
double mse8(const Image& prediction, const Image& truth);

// Per object id (pixels with id -1 are left as they are), the affine map [A | t] (3x4 for
// RGB, 1x2 for one channel) that minimises the squared error to `truth`, applied and clamped
// to [0, 1]. A tiny ridge keeps flat objects (rank-deficient) well posed.
Image fit_affine_per_object(const Image& prediction, const Image& truth, const std::vector<int32_t>& object_index);

Image to_float(const ImageU8& bytes);

}  // namespace iif::synth
