#include "scene/brackets.h"

#include <algorithm>

namespace iif {

double upper_median(std::vector<double> values) {
  if (values.empty()) return 1.0f;
  std::nth_element(values.begin(), values.begin() + long(values.size() / 2), values.end());
  return values[values.size() / 2];
}

float median_exposure(const Scene& scene) {
  std::vector<double> e;
  for (const auto& v : scene.views) e.push_back(v.exposure);
  return float(upper_median(std::move(e)));  // one of the floats: exact
}

bool is_bracket(const Scene& scene, size_t v, float median) {
  return scene.ldr && v < scene.views.size() && scene.views[v].exposure * kBracketRatio <= median;
}

std::vector<uint8_t> bracket_views(const Scene& scene) {
  const float median = median_exposure(scene);
  std::vector<uint8_t> flags;
  for (size_t v = 0; v < scene.views.size(); ++v) {
    if (!is_bracket(scene, v, median)) continue;
    flags.resize(scene.views.size(), 0);  // only where a bracket is
    flags[v] = 1;
  }
  return flags;
}

}  // namespace iif
