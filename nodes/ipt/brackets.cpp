#include "ipt/brackets.h"

#include <algorithm>

namespace iif::ipt {

std::vector<uint8_t> normal_views(const Scene& scene) { return without_brackets(scene, {}); }

std::vector<uint8_t> without_brackets(const Scene& scene, std::vector<uint8_t> flags) {
  const std::vector<uint8_t> brackets = bracket_views(scene);  // empty without a bracket
  if (brackets.empty()) return flags;
  if (flags.size() < brackets.size()) flags.resize(brackets.size(), 1);
  for (size_t v = 0; v < brackets.size(); ++v)
    if (brackets[v]) flags[v] = 0;
  return flags;
}

PixelSelection emitter_readings(const Scene& scene, const GBuffers& gb, const std::vector<uint8_t>& emitter, int stride,
                                int margin) {
  PixelSelection sel;
  sel.stride = std::max(stride, 1);
  const int off = sel.stride / 2;  // select_training_pixels' grid
  const float median = median_exposure(scene);
  auto on_light = [&](const GBuffer& g, int x, int y) {
    const GSample& s = g.at(x, y);
    return s.valid() && size_t(s.prim) < emitter.size() && emitter[size_t(s.prim)];
  };
  for (size_t v = 0; v < gb.views.size() && v < scene.views.size(); ++v) {
    if (!is_bracket(scene, v, median)) continue;
    const GBuffer& g = gb.views[v];
    for (int y = margin; y + margin < g.height; ++y)
      for (int x = margin; x + margin < g.width; ++x) {
        if (!on_light(g, x, y)) continue;
        sel.valid_hits++;
        bool interior = true;
        for (int dy = -margin; dy <= margin && interior; ++dy)
          for (int dx = -margin; dx <= margin && interior; ++dx) interior = on_light(g, x + dx, y + dy);
        const bool on_grid = (x - off) % sel.stride == 0 && (y - off) % sel.stride == 0;
        if (interior && on_grid) sel.pixels.push_back({uint32_t(v), uint16_t(x), uint16_t(y)});
      }
  }
  return sel;
}

float reading_weight(float median, float exposure) {
  const float r = exposure > 0 ? median / exposure : 1.0f;
  return r * r;
}

}  // namespace iif::ipt
