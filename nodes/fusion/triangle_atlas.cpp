#include "fusion/triangle_atlas.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace iif {

namespace {
constexpr float kGutter = 1.0f;  // texels between a tile's border and its triangle's corners

// Shelf packing of square tiles (sorted largest first) into rows of the given width.
int shelf_pack(std::vector<AtlasTile>& tiles, const std::vector<size_t>& order, int width) {
  int x = 0, y = 0, shelf = 0;
  for (size_t t : order) {
    AtlasTile& tile = tiles[t];
    if (x + tile.size > width) {
      y += shelf;
      x = 0;
      shelf = 0;
    }
    tile.x = x;
    tile.y = y;
    x += tile.size;
    shelf = std::max(shelf, tile.size);
  }
  return y + shelf;
}
}  // namespace

TriangleAtlas pack_triangle_atlas(const Mesh& mesh, const AtlasOptions& o) {
  if (o.min_tile < 3 || o.max_tile < o.min_tile) throw std::invalid_argument("atlas: need 3 <= min_tile <= max_tile");
  TriangleAtlas atlas;
  size_t n = mesh.triangles.size();
  atlas.tiles.resize(n);
  if (n == 0) return atlas;

  // A right triangle fills half its tile, so a tile of s^2 texels holds a triangle of area A at
  // density d texels per unit area when s^2 = 2 A d. Choose d so the tiles sum to the budget.
  double total_area = 0;
  std::vector<float> area(n);
  for (size_t t = 0; t < n; ++t) total_area += (area[t] = triangle_area(mesh, t));
  double density = total_area > 0 ? double(o.texel_budget) / (2.0 * total_area) : 0.0;
  for (int attempt = 0; attempt < 8; ++attempt) {
    int64_t sum = 0;
    for (size_t t = 0; t < n; ++t) {
      double s = std::ceil(std::sqrt(2.0 * area[t] * density));
      atlas.tiles[t].size = int(std::clamp<double>(s, o.min_tile, o.max_tile));
      sum += int64_t(atlas.tiles[t].size) * atlas.tiles[t].size;
    }
    // Width: a power of two near the square root of the tiles' area (shelves waste ~10-20%).
    int width = 64;
    while (width < o.max_width && int64_t(width) * width < sum * 5 / 4) width *= 2;
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), size_t(0));
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return atlas.tiles[a].size > atlas.tiles[b].size; });
    int height = shelf_pack(atlas.tiles, order, width);
    if (height <= o.max_width || attempt == 7) {
      atlas.width = width;
      atlas.height = (height + 3) / 4 * 4;
      if (atlas.height > o.max_width)
        throw std::runtime_error("atlas: " + std::to_string(n) + " triangles do not fit an " +
                                 std::to_string(o.max_width) + "^2 texture even at the minimum tile size");
      return atlas;
    }
    density *= 0.5;  // too tall: halve the density (tiles shrink by ~sqrt 2) and retry
  }
  return atlas;
}

Vec2f tile_texel_barycentric(int size, int i, int j) {
  float span = float(size) - 2.0f * kGutter;
  float a = (float(i) + 0.5f - kGutter) / span;
  float b = (float(j) + 0.5f - kGutter) / span;
  a = std::max(a, 0.0f);
  b = std::max(b, 0.0f);
  if (a + b > 1.0f) {  // beyond the hypotenuse: nearest point on it along the diagonal
    float excess = 0.5f * (a + b - 1.0f);
    a = std::clamp(a - excess, 0.0f, 1.0f);
    b = std::clamp(b - excess, 0.0f, 1.0f);
    float s = a + b;
    if (s > 1.0f) {
      a /= s;
      b /= s;
    }
  }
  return {a, b};
}

void tile_corner_uvs(const TriangleAtlas& atlas, const AtlasTile& tile, Vec2f uv[3]) {
  float w = float(atlas.width), h = float(atlas.height);
  float lo = kGutter, hi = float(tile.size) - kGutter;
  uv[0] = {(tile.x + lo) / w, (tile.y + lo) / h};  // a = 0, b = 0
  uv[1] = {(tile.x + hi) / w, (tile.y + lo) / h};  // a = 1
  uv[2] = {(tile.x + lo) / w, (tile.y + hi) / h};  // b = 1
}

}  // namespace iif
