// The material part of the evaluation protocol (docs/method.md §11) over all views of a scene: the
// domain code behind the eval.materials node.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "core/image.h"
#include "iif/values.h"

namespace iif {

struct ViewMaterials {
  Image albedo, roughness, metallic;  // prediction (3 / 1 / 1 channels)
};
struct ViewTruthMaterials {
  Image albedo, roughness, metallic;
  std::vector<int32_t> objects;  // per pixel GT object (-1 background); empty: one object
};

// Means over views of the per-view scores. Names (exactly): albedo_psnr, albedo_ssim, albedo_l2,
// albedo_scaled_psnr, albedo_scaled_ssim, albedo_scaled_l2, albedo_gt_affine_psnr,
// albedo_gt_affine_ssim, albedo_gt_affine_l2, roughness_l2, roughness_psnr, roughness_ssim,
// metallic_l2, metallic_psnr, metallic_ssim. Also returns the gt_affine-fitted albedo per view.
std::map<std::string, double> evaluate_materials(const std::vector<ViewMaterials>& pred,
                                                 const std::vector<ViewTruthMaterials>& truth,
                                                 std::vector<Image>* gt_affine_albedo = nullptr);

// One PNG row of panels, each the same size: left to right, separated by a 2-pixel black gap.
Image side_by_side(const std::vector<Image>& panels);

}  // namespace iif
