#include "eval/materials_eval.h"

#include <stdexcept>

#include "eval/material_metrics.h"

namespace iif {

std::map<std::string, double> evaluate_materials(const std::vector<ViewMaterials>& pred,
                                                 const std::vector<ViewTruthMaterials>& truth,
                                                 std::vector<Image>* gt_affine_out) {
  if (pred.size() != truth.size() || pred.empty())
    throw std::invalid_argument("evaluate_materials: " + std::to_string(pred.size()) + " predicted views, " +
                                std::to_string(truth.size()) + " ground-truth views");
  std::vector<Image> pa, ta;
  std::vector<std::vector<int32_t>> objs;
  for (size_t v = 0; v < pred.size(); ++v) {
    pa.push_back(pred[v].albedo);
    ta.push_back(truth[v].albedo);
    objs.push_back(truth[v].objects);
  }
  std::vector<Image> fitted = fit_affine_per_object(pa, ta, objs);
  std::map<std::string, double> m;
  auto add = [&](const std::string& name, const ImageScores& s) {
    m[name + "_psnr"] += s.psnr / double(pred.size());
    m[name + "_ssim"] += s.ssim / double(pred.size());
    m[name + "_l2"] += s.l2 / double(pred.size());
  };
  for (size_t v = 0; v < pred.size(); ++v) {
    add("albedo", score(pred[v].albedo, truth[v].albedo));
    add("albedo_scaled", score(scale_to_truth(pred[v].albedo, truth[v].albedo), truth[v].albedo));
    add("albedo_gt_affine", score(fitted[v], truth[v].albedo));
    if (!truth[v].roughness.empty()) add("roughness", score(pred[v].roughness, truth[v].roughness));
    if (!truth[v].metallic.empty()) add("metallic", score(pred[v].metallic, truth[v].metallic));
  }
  if (gt_affine_out) *gt_affine_out = std::move(fitted);
  return m;
}

Image side_by_side(const std::vector<Image>& panels) {
  if (panels.empty()) return {};
  const int w = panels[0].width, h = panels[0].height, gap = 2;
  Image out(int(panels.size()) * (w + gap) - gap, h, 3);
  for (size_t i = 0; i < panels.size(); ++i) {
    const Image& p = panels[i];
    if (p.width != w || p.height != h) throw std::invalid_argument("side_by_side: panels differ in size");
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) set_rgb(out, int(i) * (w + gap) + x, y, rgb_at(p, x, y));
  }
  return out;
}

}  // namespace iif
