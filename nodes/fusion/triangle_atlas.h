// A texture atlas without UV unwrapping: every triangle gets its own square tile, mapped onto
// the tile's lower-left right triangle; texels outside the triangle repeat its nearest edge, so
// bilinear filtering and mip-mapping never pull a neighbour's colour in (a built-in gutter).
// Tile sizes follow triangle area so that texel density is roughly uniform over the scene.
//
// Why tiles and not per-vertex colours: the scene meshes are coarse (a wall is two triangles)
// while the materials carry high-frequency patterns; vertex colours would smear them, and
// glTF has no per-vertex roughness/metallic at all (only the metallicRoughness texture).
#pragma once
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"

namespace iif {

struct AtlasTile {
  int x = 0, y = 0;  // top-left texel in the atlas (row 0 = top, as glTF's UV origin)
  int size = 0;      // tile is size x size texels
};

struct TriangleAtlas {
  int width = 0, height = 0;
  std::vector<AtlasTile> tiles;  // one per mesh triangle
  int64_t texels() const { return int64_t(width) * height; }
};

struct AtlasOptions {
  int64_t texel_budget = int64_t(1) << 21;  // target sum of tile areas (about 1448^2)
  int min_tile = 4;      // even a sliver gets 2 x 2 interior texels
  int max_tile = 256;
  int max_width = 8192;  // viewers commonly accept textures up to 8192 (WebGL minimum is 4096)
};

// Sizes tiles so their total area is close to texel_budget, then shelf-packs them (largest first).
TriangleAtlas pack_triangle_atlas(const Mesh& mesh, const AtlasOptions& options = {});

// Tile-local parameters (a, b) of texel (i, j): the texel centre in the triangle's own frame,
// p = p0 + a (p1 - p0) + b (p2 - p0), clamped onto the triangle (the gutter rule above).
Vec2f tile_texel_barycentric(int size, int i, int j);

// Whether a bilinear lookup of a point on the triangle can read texel (i, j) of its tile.
// A point at (a, b), a, b >= 0, a + b <= 1, sits at the continuous texel coordinate
// (x, y) = (a (size - 2) + 0.5, b (size - 2) + 0.5) with x + y <= size - 1; its taps are
// (floor x + {0, 1}, floor y + {0, 1}), so the taps with a nonzero weight have i + j <= size and
// the zero-weight ones i + j <= size + 1. Texels beyond that (about 40 % of a large tile) are
// never read by the path tracer's lookups (fusion/baked_materials.h), so its bake need not query
// them; one more diagonal is kept for hits a rounding error outside the triangle. A texture
// filter that reads more (mip-mapping in a glTF viewer) needs every texel.
inline bool tile_texel_reachable(int size, int i, int j) { return i + j <= size + 2; }

// UVs (in [0, 1], origin top-left) of the triangle's three corners in its tile.
void tile_corner_uvs(const TriangleAtlas& atlas, const AtlasTile& tile, Vec2f uv[3]);

}  // namespace iif
