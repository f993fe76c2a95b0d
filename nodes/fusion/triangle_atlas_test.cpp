#include "fusion/triangle_atlas.h"

#include <gtest/gtest.h>

#include "fusion/analytic_field_test_util.h"

namespace iif {
namespace {

TEST(TriangleAtlas, TilesAreDisjointAndInside) {
  Mesh m = testing_util::two_squares();
  // A third, tiny triangle must still get the minimum tile.
  m.positions.push_back({0, 0, 1e-3f});
  m.triangles.push_back({0, 1, 6});
  m.object_id.push_back(0);
  AtlasOptions o;
  o.texel_budget = 4096;
  TriangleAtlas a = pack_triangle_atlas(m, o);
  ASSERT_EQ(a.tiles.size(), m.triangles.size());
  EXPECT_EQ(a.tiles.back().size, o.min_tile);
  for (size_t i = 0; i < a.tiles.size(); ++i) {
    const AtlasTile& t = a.tiles[i];
    EXPECT_GE(t.x, 0);
    EXPECT_GE(t.y, 0);
    EXPECT_LE(t.x + t.size, a.width);
    EXPECT_LE(t.y + t.size, a.height);
    for (size_t j = i + 1; j < a.tiles.size(); ++j) {
      const AtlasTile& u = a.tiles[j];
      bool apart = t.x + t.size <= u.x || u.x + u.size <= t.x || t.y + t.size <= u.y || u.y + u.size <= t.y;
      EXPECT_TRUE(apart) << "tiles " << i << " and " << j << " overlap";
    }
  }
  // Equal-area triangles get equal tiles, sized so the budget is roughly met: 4 * s^2 ~ 4096.
  EXPECT_EQ(a.tiles[0].size, a.tiles[1].size);
  EXPECT_NEAR(a.tiles[0].size, 32, 1);
}

TEST(TriangleAtlas, TexelBarycentricsStayOnTheTriangle) {
  for (int size : {4, 7, 32})
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i) {
        Vec2f ab = tile_texel_barycentric(size, i, j);
        EXPECT_GE(ab.x, 0.0f);
        EXPECT_GE(ab.y, 0.0f);
        EXPECT_LE(ab.x + ab.y, 1.0f + 1e-6f);
      }
  // Interior texel centres map linearly: texel i at (i + 0.5 - 1) / (size - 2).
  Vec2f ab = tile_texel_barycentric(10, 3, 1);
  EXPECT_FLOAT_EQ(ab.x, 2.5f / 8.0f);
  EXPECT_FLOAT_EQ(ab.y, 0.5f / 8.0f);
}

TEST(TriangleAtlas, CornerUvsMatchTexelMapping) {
  Mesh m = testing_util::two_squares();
  TriangleAtlas a = pack_triangle_atlas(m);
  const AtlasTile& t = a.tiles[2];
  Vec2f uv[3];
  tile_corner_uvs(a, t, uv);
  // The texel whose centre is at barycentric (a, b) lies at uv0 + a (uv1 - uv0) + b (uv2 - uv0).
  int i = t.size / 3, j = t.size / 4;
  Vec2f ab = tile_texel_barycentric(t.size, i, j);
  float u = uv[0].x + ab.x * (uv[1].x - uv[0].x), v = uv[0].y + ab.y * (uv[2].y - uv[0].y);
  EXPECT_NEAR(u * a.width, t.x + i + 0.5f, 1e-3f);
  EXPECT_NEAR(v * a.height, t.y + j + 0.5f, 1e-3f);
}

}  // namespace
}  // namespace iif
