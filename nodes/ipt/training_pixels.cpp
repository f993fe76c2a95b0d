#include "ipt/training_pixels.h"

#include <algorithm>
#include <cmath>

namespace iif::ipt {

bool view_on(const std::vector<uint8_t>* view_enabled, size_t v) {
  return !view_enabled || v >= view_enabled->size() || (*view_enabled)[v];
}

size_t count_valid_hits(const GBuffers& gb, const std::vector<uint8_t>* view_enabled) {
  size_t n = 0;
  for (size_t v = 0; v < gb.views.size(); ++v) {
    if (!view_on(view_enabled, v)) continue;
    const auto& g = gb.views[v];
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) n += g.at(x, y).valid();
  }
  return n;
}

PixelSelection select_training_pixels(const GBuffers& gb, int stride, size_t max_pixels,
                                      const std::vector<uint8_t>* view_enabled) {
  PixelSelection sel;
  auto enabled = [&](size_t v) { return view_on(view_enabled, v); };
  sel.valid_hits = count_valid_hits(gb, view_enabled);
  int s = std::max(stride, 1);
  if (max_pixels > 0 && sel.valid_hits > max_pixels)
    s = std::max(s, int(std::ceil(std::sqrt(double(sel.valid_hits) / double(max_pixels)))));
  sel.stride = s;
  int off = s / 2;  // centre the grid in each s x s block
  for (size_t v = 0; v < gb.views.size(); ++v) {
    if (!enabled(v)) continue;
    const auto& g = gb.views[v];
    for (int y = std::min(off, g.height - 1); y < g.height; y += s)
      for (int x = std::min(off, g.width - 1); x < g.width; x += s)
        if (g.at(x, y).valid()) sel.pixels.push_back({uint32_t(v), uint16_t(x), uint16_t(y)});
  }
  return sel;
}

}  // namespace iif::ipt
