// Material metrics of the evaluation protocol (docs/method.md §11.2–11.3), on linear [0, 1] images
// that are quantised to 8 bits first (as if saved to PNG), over the whole frame (background 0 in
// both).
//
//  - mse: mean over pixels and channels of (a − b)².
//  - psnr: 10·log10(1 / mse) (data range 1); mse = 0 gives kPsnrCap (a finite number, so it
//    survives JSON reports and averages).
//  - ssim: Wang et al. 2004 as scikit-image's structural_similarity(gaussian_weights=True,
//    sigma=1.5, use_sample_covariance=False, data_range=1): 11x11 Gaussian window (truncate 3.5),
//    C1 = 0.01², C2 = 0.03², scipy's 'reflect' boundary, the mean of the SSIM map after
//    cropping the 5-pixel border, and the mean over channels.
//  - albedo_scaled: per image and channel, prediction x mean(GT) / mean(pred), clamped.
//  - albedo_gt_affine: per ground-truth object, the 3x4 affine map of prediction RGB to GT RGB
//    that minimises the squared error over ALL views' pixels of that object (one map per 3D
//    object, so 3D inconsistency across views is not forgiven), then clamped to [0, 1].
#pragma once
#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include "core/image.h"

namespace iif {

constexpr double kPsnrCap = 100.0;

Image quantize_8bit(const Image& im);  // round(clamp(v, 0, 1)·255) / 255
double mse(const Image& a, const Image& b);
double psnr_from_mse(double mse);
double psnr(const Image& a, const Image& b);
double ssim(const Image& a, const Image& b);

// Per image per channel mean(truth)/mean(pred) scaling, clamped to [0, 1] (mean(pred) = 0: unchanged).
Image scale_to_truth(const Image& pred, const Image& truth);

// gt_affine: per ground-truth object one 3x4 affine map of the predicted to the true albedo,
// least squares over the object's pixels in every view (*pred[v], *truth[v], *objects[v]: per pixel
// GT object id, -1 background; null or empty: one object for the whole frame). apply() gives a
// view's fitted prediction, clamped to [0, 1], background unchanged.
struct ObjectAffines {
  std::map<int32_t, std::array<double, 12>> weights;  // weights[o][i * 3 + c]: input i (r, g, b, 1) -> channel c
  Image apply(const Image& pred, const std::vector<int32_t>* objects) const;
};
// The views' normal equations are summed in view order, so the fit does not depend on the threads.
ObjectAffines fit_object_affines(const std::vector<const Image*>& pred, const std::vector<const Image*>& truth,
                                 const std::vector<const std::vector<int32_t>*>& objects);

struct ImageScores {
  double psnr = 0, ssim = 0, l2 = 0;
};
// Quantises both images to 8 bits, then PSNR / SSIM / MSE.
ImageScores score(const Image& pred, const Image& truth);

// The scores of a Monte-Carlo prediction without its noise, from two renders a, b of it that have
// the same expectation and independent noise (different seeds; docs/evaluation.md, "The re-render
// metric"). All three images are quantised to 8 bits first, as in score().
//  - mse_debiased: mean of (a − t)(b − t). Since E[(a − t)(b − t)] = (E a − t)², it is unbiased
//    for the squared error of the noise-free prediction E a, while mse(a, t) carries the noise's
//    variance on top. It can be ≤ 0 when the error is below what the noise resolves
//    (psnr_from_mse then gives kPsnrCap).
//  - ssim_debiased: the SSIM formula with each local moment of the prediction replaced by an
//    unbiased estimate of its noise-free value: mean G*((a+b)/2), squared mean (G*a)(G*b),
//    second moment G*(ab), cross moment G*((a+b)/2 · t) (G the Gaussian window). The squared
//    mean and the variance are clamped at 0 (noise can make their estimates negative). A ratio of
//    unbiased moments, it is consistent, not exactly unbiased. With a = b both equal the plain
//    metric of a.
// Throws std::invalid_argument when the three sizes differ.
double mse_debiased(const Image& a, const Image& b, const Image& truth);
double ssim_debiased(const Image& a, const Image& b, const Image& truth);
ImageScores score_debiased(const Image& a, const Image& b, const Image& truth);
// score_debiased for estimates a, b that are not 8-bit images (the jackknife's combinations
// below): only the truth is quantised.
ImageScores score_debiased_estimates(const Image& a, const Image& b, const Image& truth);

// The jackknife's correction of the bias a nonlinear map g (tone curve, clamp, quantisation)
// puts on a Monte-Carlo mean: E g(mean of k samples) = g(μ) + c/k + O(1/k²) for independent
// samples, so from a mean m of two equal, independent parts p and q,
//   2 g(m) − (g(p) + g(q)) / 2
// has expectation g(μ) + O(1/k²): the 1/k term cancels (docs/evaluation.md, "The jackknife").
// Arguments are g(m), g(p), g(q). Throws std::invalid_argument when the sizes differ.
Image jackknife_corrected(const Image& g_mean, const Image& g_p, const Image& g_q);

}  // namespace iif
