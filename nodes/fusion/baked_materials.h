// A MaterialSource for the path tracer made from a MaterialField, baked once into per-triangle
// texture tiles (fusion/triangle_atlas.h) and then looked up with bilinear filtering.
//
// Why bake: a path-traced image queries the material at every bounce of every sample (tens of
// millions of lookups for one view); the NGP field costs microseconds per point, a tile lookup
// tens of nanoseconds. The bake costs one batched query per texel; its resolution (the texel
// budget) bounds the detail the renders can show, like any texture.
//
// Triangles beyond the field's mesh (added light geometry) and objects >= black_from_object
// return a black, rough, non-metallic material.
#pragma once
#include <cstdint>
#include <vector>

#include "fusion/atlas_bake.h"
#include "fusion/material_field.h"
#include "fusion/triangle_atlas.h"
#include "render/path_tracer.h"

namespace iif {

class BakedMaterials final : public MaterialSource {
 public:
  // Bakes field over `mesh` (view -1). Keeps a copy of the triangle geometry it needs. Only the
  // texels a lookup can read are baked by default (tile_texel_reachable; `all` is for tests).
  BakedMaterials(const Mesh& mesh, const MaterialField& field, const AtlasOptions& atlas = {},
                 BakeTexels which = BakeTexels::reachable);
  // From any MaterialSource (e.g. the synthetic generator's true materials), for symmetric tests.
  BakedMaterials(const Mesh& mesh, const MaterialSource& source, const AtlasOptions& atlas = {},
                 BakeTexels which = BakeTexels::reachable);

  BrdfParams at(const Vec3f& position, uint32_t prim, int32_t object) const override;

  size_t triangles() const { return atlas_.tiles.size(); }
  int64_t texels() const { return int64_t(texels_.size()); }

 private:
  struct Texel {
    float r, g, b, roughness, metallic;
  };
  void allocate(const Mesh& mesh, const AtlasOptions& atlas);
  const Texel& texel(const AtlasTile& tile, size_t base, int i, int j) const {
    return texels_[base + size_t(j) * tile.size + i];
  }
  TriangleAtlas atlas_;
  std::vector<size_t> tile_offset_;  // start of each triangle's texels in texels_
  std::vector<Texel> texels_;
  std::vector<Vec3f> p0_, e1_, e2_;
  std::vector<float> d00_, d01_, d11_, inv_det_;
};

}  // namespace iif
