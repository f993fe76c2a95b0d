#include "fusion/baked_materials.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace iif {

void BakedMaterials::allocate(const Mesh& mesh, const AtlasOptions& atlas) {
  atlas_ = pack_triangle_atlas(mesh, atlas);
  size_t n = mesh.triangles.size();
  tile_offset_.resize(n);
  size_t total = 0;
  for (size_t t = 0; t < n; ++t) {
    tile_offset_[t] = total;
    total += size_t(atlas_.tiles[t].size) * atlas_.tiles[t].size;
  }
  texels_.resize(total);
  p0_.resize(n);
  e1_.resize(n);
  e2_.resize(n);
  d00_.resize(n);
  d01_.resize(n);
  d11_.resize(n);
  inv_det_.resize(n);
  for (size_t t = 0; t < n; ++t) {
    const auto& tri = mesh.triangles[t];
    p0_[t] = mesh.positions[tri[0]];
    e1_[t] = mesh.positions[tri[1]] - p0_[t];
    e2_[t] = mesh.positions[tri[2]] - p0_[t];
    d00_[t] = dot(e1_[t], e1_[t]);
    d01_[t] = dot(e1_[t], e2_[t]);
    d11_[t] = dot(e2_[t], e2_[t]);
    float det = d00_[t] * d11_[t] - d01_[t] * d01_[t];
    inv_det_[t] = det != 0 ? 1.0f / det : 0.0f;
  }
}

BakedMaterials::BakedMaterials(const Mesh& mesh, const MaterialField& field, const AtlasOptions& atlas,
                               BakeTexels which) {
  allocate(mesh, atlas);
  AtlasBake b = bake_atlas(mesh, atlas_, field, which);
  for (size_t k = 0; k < b.texels.size(); ++k) {
    const MaterialSample& m = b.texels[k];
    texels_[k] = {m.albedo.x, m.albedo.y, m.albedo.z, m.roughness, m.metallic};
  }
}

BakedMaterials::BakedMaterials(const Mesh& mesh, const MaterialSource& source, const AtlasOptions& atlas,
                               BakeTexels which) {
  allocate(mesh, atlas);
  size_t n = mesh.triangles.size();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 64), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t t = r.begin(); t < r.end(); ++t) {
      int s = atlas_.tiles[t].size;
      int32_t o = mesh.object_id.empty() ? -1 : mesh.object_id[t];
      for (int j = 0; j < s; ++j)
        for (int i = 0; i < s; ++i) {
          if (which == BakeTexels::reachable && !tile_texel_reachable(s, i, j)) continue;
          Vec2f ab = tile_texel_barycentric(s, i, j);
          BrdfParams b = source.at(p0_[t] + e1_[t] * ab.x + e2_[t] * ab.y, uint32_t(t), o);
          texels_[tile_offset_[t] + size_t(j) * s + i] = {b.albedo.x, b.albedo.y, b.albedo.z, b.roughness, b.metallic};
        }
    }
  });
}

BrdfParams BakedMaterials::at(const Vec3f& position, uint32_t prim, int32_t) const {
  BrdfParams p;
  if (prim >= atlas_.tiles.size()) {
    p.albedo = Vec3f(0.0f);
    p.roughness = 1.0f;
    p.metallic = 0.0f;
    return p;
  }
  // Barycentric (a, b) of the hit in the triangle's edge frame.
  Vec3f d = position - p0_[prim];
  float d20 = dot(d, e1_[prim]), d21 = dot(d, e2_[prim]);
  float a = (d11_[prim] * d20 - d01_[prim] * d21) * inv_det_[prim];
  float b = (d00_[prim] * d21 - d01_[prim] * d20) * inv_det_[prim];
  const AtlasTile& tile = atlas_.tiles[prim];
  int s = tile.size;
  // Continuous texel coordinate whose integer values are texel centres (inverse of
  // tile_texel_barycentric: a = (i + 0.5 - 1) / (s - 2)).
  float x = a * float(s - 2) + 0.5f, y = b * float(s - 2) + 0.5f;
  x = std::clamp(std::isfinite(x) ? x : 0.0f, 0.0f, float(s - 1));
  y = std::clamp(std::isfinite(y) ? y : 0.0f, 0.0f, float(s - 1));
  int i0 = std::min(int(x), s - 2), j0 = std::min(int(y), s - 2);
  float fx = x - float(i0), fy = y - float(j0);
  size_t base = tile_offset_[prim];
  const Texel& t00 = texel(tile, base, i0, j0);
  const Texel& t10 = texel(tile, base, i0 + 1, j0);
  const Texel& t01 = texel(tile, base, i0, j0 + 1);
  const Texel& t11 = texel(tile, base, i0 + 1, j0 + 1);
  float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
  auto mix = [&](float Texel::*m) { return t00.*m * w00 + t10.*m * w10 + t01.*m * w01 + t11.*m * w11; };
  p.albedo = {mix(&Texel::r), mix(&Texel::g), mix(&Texel::b)};
  p.roughness = mix(&Texel::roughness);
  p.metallic = mix(&Texel::metallic);
  return p;
}

}  // namespace iif
