#include "fusion/atlas_bake.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace iif {

AtlasBake bake_atlas(const Mesh& mesh, const TriangleAtlas& atlas, const MaterialField& field, BakeTexels which) {
  AtlasBake b;
  size_t n = mesh.triangles.size();
  b.tile_offset.resize(n);
  size_t total = 0;
  for (size_t t = 0; t < n; ++t) {
    b.tile_offset[t] = total;
    total += size_t(atlas.tiles[t].size) * atlas.tiles[t].size;
  }
  b.texels.resize(total);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16), [&](const tbb::blocked_range<size_t>& r) {
    std::vector<Vec3f> pts;
    std::vector<int32_t> objs;
    std::vector<size_t> slot;  // texel of each query point
    for (size_t t = r.begin(); t < r.end(); ++t) {
      const auto& tri = mesh.triangles[t];
      Vec3f p0 = mesh.positions[tri[0]], e1 = mesh.positions[tri[1]] - p0, e2 = mesh.positions[tri[2]] - p0;
      int s = atlas.tiles[t].size;
      int32_t o = mesh.object_id.empty() ? -1 : mesh.object_id[t];
      for (int j = 0; j < s; ++j)
        for (int i = 0; i < s; ++i) {
          if (which == BakeTexels::reachable && !tile_texel_reachable(s, i, j)) continue;
          Vec2f ab = tile_texel_barycentric(s, i, j);
          pts.push_back(p0 + e1 * ab.x + e2 * ab.y);
          objs.push_back(o);
          slot.push_back(b.tile_offset[t] + size_t(j) * s + i);
        }
    }
    if (pts.empty()) return;
    std::vector<MaterialSample> out(pts.size());
    field.query(-1, pts.data(), objs.data(), pts.size(), out.data());
    for (size_t k = 0; k < out.size(); ++k) b.texels[slot[k]] = out[k];
  });
  return b;
}

}  // namespace iif
