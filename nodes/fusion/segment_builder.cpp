#include "fusion/segment_builder.h"

#include <map>
#include <stdexcept>
#include <string>

namespace iif {

std::vector<int32_t> pixel_objects(const View& view, const GBuffer* g) {
  const int W = view.camera.width, H = view.camera.height;
  const size_t n = size_t(W) * H;
  if (!view.object_index.empty()) {
    if (view.object_index.size() != n)
      throw std::invalid_argument("view '" + view.name + "': object_index has " +
                                  std::to_string(view.object_index.size()) + " entries, expected " + std::to_string(n));
    return view.object_index;
  }
  if (!g) throw std::invalid_argument("view '" + view.name + "' has no object_index and no G-buffer was given");
  if (g->width != W || g->height != H)
    throw std::invalid_argument("view '" + view.name + "': G-buffer is " + std::to_string(g->width) + "x" +
                                std::to_string(g->height) + ", camera " + std::to_string(W) + "x" + std::to_string(H));
  std::vector<int32_t> out(n, -1);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (g->spp == 1) {
        out[size_t(y) * W + x] = g->at(x, y).valid() ? g->at(x, y).object : -1;
        continue;
      }
      std::map<int32_t, int> votes;  // few entries; ordered, so ties go to the smaller id
      for (int s = 0; s < g->spp; ++s)
        if (g->at(x, y, s).valid()) ++votes[g->at(x, y, s).object];
      int best = 0;
      for (const auto& [obj, count] : votes)
        if (count > best) {
          best = count;
          out[size_t(y) * W + x] = obj;
        }
    }
  return out;
}

Segments build_segments(const std::vector<std::vector<int32_t>>& objects_per_view) {
  Segments s;
  s.pixel_segment.resize(objects_per_view.size());
  for (size_t v = 0; v < objects_per_view.size(); ++v) {
    const auto& obj = objects_per_view[v];
    std::map<int32_t, int64_t> count;
    for (int32_t o : obj)
      if (o >= 0) ++count[o];
    std::map<int32_t, int32_t> index;
    for (const auto& [o, c] : count) {
      index[o] = int32_t(s.segments.size());
      s.segments.push_back({int32_t(v), o, c});
    }
    auto& ps = s.pixel_segment[v];
    ps.assign(obj.size(), -1);
    for (size_t p = 0; p < obj.size(); ++p)
      if (obj[p] >= 0) ps[p] = index[obj[p]];
  }
  return s;
}

}  // namespace iif
