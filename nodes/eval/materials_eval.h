// The material part of the evaluation protocol (docs/method.md §11) over all views of a scene: the
// domain code behind the eval.materials node.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "core/image.h"
#include "iif/values.h"

namespace iif {

// One view's maps, by pointer: at the method's 200 views of 640 x 320 a copy of the predicted and
// true maps is 1.6 GB per evaluation node.
struct ViewMaterials {
  const Image* albedo = nullptr;  // prediction (3 channels)
  const Image* roughness = nullptr;  // 1 channel
  const Image* metallic = nullptr;   // 1 channel
};
struct ViewTruthMaterials {
  const Image* albedo = nullptr;
  const Image* roughness = nullptr;  // null or empty: not scored
  const Image* metallic = nullptr;
  const std::vector<int32_t>* objects = nullptr;  // per pixel GT object (-1 background); null or empty: one object
};

// Means over views of the per-view scores. Names (exactly): albedo_psnr, albedo_ssim, albedo_l2,
// albedo_scaled_psnr, albedo_scaled_ssim, albedo_scaled_l2, albedo_gt_affine_psnr,
// albedo_gt_affine_ssim, albedo_gt_affine_l2, roughness_l2, roughness_psnr, roughness_ssim,
// metallic_l2, metallic_psnr, metallic_ssim. The views are scored in parallel and summed in view
// order (the same numbers for any thread count).
std::map<std::string, double> evaluate_materials(const std::vector<ViewMaterials>& pred,
                                                 const std::vector<ViewTruthMaterials>& truth);

// One PNG row of panels, each the same size: left to right, separated by a 2-pixel black gap.
Image side_by_side(const std::vector<Image>& panels);

}  // namespace iif
