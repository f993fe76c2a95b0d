// Extended evaluation (docs/method.md §11.4, the part after the material maps): emission masks and
// log-radiance error, re-rendered LDR/HDR images, and the camera-response error.
//
// Conventions, so that numbers from different runs are comparable:
//  - Emission images are linear RGB radiance, background 0. A pixel "emits" when its largest
//    channel exceeds `threshold` (default 1e-3: well above the 8-bit/half noise floor of a
//    zero map, far below any light's radiance).
//  - IoU is pooled over all pixels of all views (sum of intersections / sum of unions), so a
//    view without emitters does not count as a perfect 1. Both masks empty -> IoU 1.
//  - log-L2 is MSE(ln(1 + E_pred), ln(1 + E_true)) over every pixel and channel of all views.
//  - crf_l2 (render/crf.h) is the mean squared difference of the two curves sampled at 1024
//    points of [0, 1], over the three channels.
#pragma once
#include <functional>
#include <vector>

#include "core/image.h"
#include "eval/material_metrics.h"
#include "render/crf.h"
#include "scene/scene.h"

namespace iif {

struct EmissionScores {
  double iou = 0;
  double log_l2 = 0;
  double intersection = 0, uni = 0;  // pooled pixel counts behind the IoU
};

// The pooled sums behind EmissionScores, one view at a time, so that a caller need not hold
// every view's maps (200 views of 640 x 320 are ~0.5 GB per set). add() throws
// std::invalid_argument when the two images differ in size or have no channel.
class EmissionScoreSums {
 public:
  explicit EmissionScoreSums(float threshold = 1e-3f) : threshold_(threshold) {}
  void add(const Image& pred, const Image& truth);
  size_t views() const { return views_; }
  EmissionScores scores() const;

 private:
  float threshold_;
  double inter_ = 0, uni_ = 0, sq_ = 0;
  size_t count_ = 0, views_ = 0;
};

// pred[i] and truth[i] are the same view; images must have equal size and >= 1 channel.
// Throws std::invalid_argument on a size mismatch. The same sums as EmissionScoreSums over the views.
EmissionScores emission_scores(const std::vector<Image>& pred, const std::vector<Image>& truth,
                               float threshold = 1e-3f);

// The LDR a camera with response `crf` (a table) records for linear radiance `radiance` at
// `exposure`: crf(clip(exposure * L, 0, 1)), quantised to 8 bits (returned as bytes / 255),
// the same formula the synthetic generator uses (docs/method.md §1.2, render/crf.h).
Image ldr_from_radiance(const Image& radiance, float exposure, const CrfTable& crf);

// HDR image as compared by rgb_hdr_psnr: clip(exposure * L, 0, 1), quantised to 8 bits. The
// exposure puts predicted and true radiance on the camera's [0, 1] scale; values above 1 are
// saturated in both, which keeps the PSNR's data range at 1 like every other metric.
Image hdr_for_comparison(const Image& radiance, float exposure);

}  // namespace iif

namespace iif {
// The training views the re-render scores: every `stride`-th (0, stride, 2 stride, ...), and of
// more than max_views of those, max_views spread evenly over them (the i-th is the
// floor(i n / max_views)-th of the n), so the cost stops growing with the views of a large scene.
std::vector<size_t> rerender_views(size_t views, size_t stride, size_t max_views);
// The same with the views not flagged in `enabled` (one flag per view; empty = every view) left
// out of the strided ones before the cap: the enabled views keep the indices they have without
// the others.
std::vector<size_t> rerender_views(const std::vector<uint8_t>& enabled, size_t views, size_t stride, size_t max_views);

// Re-renders are scored with eval/material_metrics.h's score() (8-bit quantisation, Wang SSIM as
// scikit-image computes it; docs/method.md §11.2) or score_debiased(), so that material and
// re-render numbers are measured the same way.

// The scores of a Monte-Carlo render given as independent renders (`parts`, different seeds;
// the four of the jackknife with equal sample counts), each mapped to the compared image by `compared` (response, clip,
// 8 bits) and scored against `truth` (docs/evaluation.md, "The re-render metric"):
//   1 part    score(): the plain metric, noise included;
//   2 parts   score_debiased(): the noise-free render's scores, to first order in the curve;
//   4 parts   the jackknife: each half (parts 0+1, 2+3) as jackknife_corrected() of its mean and
//             its two parts, then score_debiased_estimates() of the two halves.
// eval.render_metrics (its `metric`) and relight.compare_input (the ceiling) both score so.
// Throws std::invalid_argument for another number of parts or mismatched sizes.
ImageScores score_render_parts(const std::vector<Image>& parts, const std::function<Image(const Image&)>& compared,
                               const Image& truth);
}  // namespace iif
