#include "eval/materials_eval.h"

#include <stdexcept>

#include <tbb/parallel_for.h>

#include "eval/material_metrics.h"

namespace iif {

std::map<std::string, double> evaluate_materials(const std::vector<ViewMaterials>& pred,
                                                 const std::vector<ViewTruthMaterials>& truth) {
  if (pred.size() != truth.size() || pred.empty())
    throw std::invalid_argument("evaluate_materials: " + std::to_string(pred.size()) + " predicted views, " +
                                std::to_string(truth.size()) + " ground-truth views");
  std::vector<const Image*> pa, ta;
  std::vector<const std::vector<int32_t>*> objs;
  for (size_t v = 0; v < pred.size(); ++v) {
    if (!pred[v].albedo || !truth[v].albedo) throw std::invalid_argument("evaluate_materials: a view without albedo");
    pa.push_back(pred[v].albedo);
    ta.push_back(truth[v].albedo);
    objs.push_back(truth[v].objects);
  }
  const ObjectAffines affines = fit_object_affines(pa, ta, objs);
  // Per view the scores by name, then their means in view order.
  std::vector<std::vector<std::pair<std::string, ImageScores>>> scores(pred.size());
  tbb::parallel_for(size_t(0), pred.size(), [&](size_t v) {
    const Image& albedo = *pred[v].albedo;
    const Image& truth_albedo = *truth[v].albedo;
    auto& s = scores[v];
    s.emplace_back("albedo", score(albedo, truth_albedo));
    s.emplace_back("albedo_scaled", score(scale_to_truth(albedo, truth_albedo), truth_albedo));
    s.emplace_back("albedo_gt_affine", score(affines.apply(albedo, truth[v].objects), truth_albedo));
    auto scored = [](const Image* p, const Image* t) { return p && t && !t->empty(); };
    if (scored(pred[v].roughness, truth[v].roughness)) s.emplace_back("roughness", score(*pred[v].roughness, *truth[v].roughness));
    if (scored(pred[v].metallic, truth[v].metallic)) s.emplace_back("metallic", score(*pred[v].metallic, *truth[v].metallic));
  });
  std::map<std::string, double> m;
  for (const auto& view : scores)
    for (const auto& [name, sc] : view) {
      m[name + "_psnr"] += sc.psnr / double(pred.size());
      m[name + "_ssim"] += sc.ssim / double(pred.size());
      m[name + "_l2"] += sc.l2 / double(pred.size());
    }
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
