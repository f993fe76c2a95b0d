// Queries a MaterialField at every texel of a triangle atlas (fusion/triangle_atlas.h), in
// parallel over triangle ranges, one batched query per range (the NGP field vectorises over
// points, ~10-30 us per point on this machine: the bake is what costs, so it is shared by the
// glTF export and the path tracer's baked material source).
#pragma once
#include <vector>

#include "fusion/material_field.h"
#include "fusion/triangle_atlas.h"

namespace iif {

struct AtlasBake {
  std::vector<size_t> tile_offset;      // first texel of each triangle's tile in `texels`
  std::vector<MaterialSample> texels;   // row-major within each tile
};

// Which texels a bake queries: every one (textures for viewers), or only those a bilinear
// lookup on the triangle can read (tile_texel_reachable; the others stay MaterialSample{}).
enum class BakeTexels { all, reachable };

AtlasBake bake_atlas(const Mesh& mesh, const TriangleAtlas& atlas, const MaterialField& field,
                     BakeTexels which = BakeTexels::all);

}  // namespace iif
