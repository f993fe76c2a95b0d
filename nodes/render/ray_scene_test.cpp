#include "render/ray_scene.h"

#include <gtest/gtest.h>

#include "core/rng.h"
#include "render/test_meshes.h"

namespace iif {
namespace {

Mesh unit_quad_at_z1() {
  Mesh m;
  test_meshes::add_quad(m, {-1, -1, 1}, {2, 0, 0}, {0, 2, 0}, 0);  // normal +z
  return m;
}

TEST(RayScene, ClosestHitDistancePositionAndNormal) {
  Mesh m = unit_quad_at_z1();
  RayScene rs(m);
  Hit h = rs.intersect({{0.3f, -0.2f, 0}, {0, 0, 1}});
  ASSERT_TRUE(h.valid);
  EXPECT_NEAR(h.t, 1.0f, 1e-6f);
  Vec3f p = rs.hit_position(h);
  EXPECT_NEAR(p.x, 0.3f, 1e-6f);
  EXPECT_NEAR(p.y, -0.2f, 1e-6f);
  EXPECT_NEAR(p.z, 1.0f, 1e-6f);
  EXPECT_NEAR(h.ng.z, 1.0f, 1e-6f);  // from the winding, not flipped towards the ray
  EXPECT_FALSE(rs.intersect({{0, 0, 0}, {0, 0, -1}}).valid);
  EXPECT_FALSE(rs.intersect({{0, 0, 0}, {0, 0, 1}}, 0.0f, 0.5f).valid);  // tfar respected
  EXPECT_FALSE(rs.intersect({{2, 0, 0}, {0, 0, 1}}).valid);             // outside the quad
}

TEST(RayScene, OcclusionRespectsTheSegment) {
  Mesh m = unit_quad_at_z1();
  RayScene rs(m);
  EXPECT_TRUE(rs.occluded({0, 0, 0}, {0, 0, 1}, 2.0f));
  EXPECT_FALSE(rs.occluded({0, 0, 0}, {0, 0, 1}, 0.5f));
  EXPECT_FALSE(rs.occluded({0, 0, 0}, {0, 0, 1}, 2.0f, 1.5f));  // tnear beyond the quad
}

TEST(RayScene, IntersectManyMatchesIntersect) {
  Mesh m = test_meshes::make_room(6);
  RayScene rs(m);
  Pcg32 rng(7, 1);
  std::vector<Ray> rays(101);  // not a multiple of 16: the last packet is partial
  for (auto& r : rays) {
    Vec3f d{rng.uniform() * 2 - 1, rng.uniform() * 2 - 1, rng.uniform() * 2 - 1};
    r = {{rng.uniform() - 0.5f, rng.uniform() - 0.5f, rng.uniform() - 0.5f}, normalize(d)};
  }
  std::vector<Hit> many(rays.size());
  rs.intersect_many(rays.data(), many.data(), rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    Hit one = rs.intersect(rays[i]);
    ASSERT_EQ(one.valid, many[i].valid) << i;
    ASSERT_TRUE(one.valid) << "inside a closed room every ray hits";
    EXPECT_EQ(one.prim, many[i].prim) << i;
    EXPECT_NEAR(one.t, many[i].t, 1e-5f * one.t) << i;
  }
}

TEST(RayScene, EpsilonScalesWithTheScene) {
  Mesh a = test_meshes::make_room(0);
  Mesh b = a;
  for (auto& p : b.positions) p = p * 1000.0f;
  RayScene ra(a), rb(b);
  EXPECT_NEAR(rb.scene_epsilon() / ra.scene_epsilon(), 1000.0f, 1.0f);
  EXPECT_GT(ra.scene_epsilon(), 0.0f);
  EXPECT_LT(ra.scene_epsilon(), 1e-3f);
  EXPECT_FLOAT_EQ(ra.bounds_max().x, 3.0f);
  EXPECT_FLOAT_EQ(ra.bounds_min().y, -1.5f);
}

TEST(RayScene, RejectsBadMeshes) {
  Mesh empty;
  EXPECT_THROW(RayScene{empty}, std::invalid_argument);
  Mesh bad = unit_quad_at_z1();
  bad.triangles[1][2] = 99;
  EXPECT_THROW(RayScene{bad}, std::invalid_argument);
}

TEST(RayScene, DegenerateTrianglesAreNeverHit) {
  Mesh m = unit_quad_at_z1();
  m.positions.push_back({0, 0, 0.5f});
  uint32_t i = uint32_t(m.positions.size() - 1);
  m.triangles.push_back({i, i, i});
  m.object_id.push_back(0);
  RayScene rs(m);
  Hit h = rs.intersect({{0, 0, 0}, {0, 0, 1}});
  ASSERT_TRUE(h.valid);
  EXPECT_NEAR(h.t, 1.0f, 1e-6f);
}

TEST(RayScene, FtzDazScopeRestoresTheMode) {
  volatile float tiny = 1e-39f;  // a denormal
  {
    FtzDazScope s;
    volatile float x = tiny * 1.0f;
#if defined(__x86_64__)
    EXPECT_EQ(float(x), 0.0f);  // DAZ reads the denormal as zero
#endif
  }
  volatile float y = tiny * 1.0f;
  EXPECT_GT(float(y), 0.0f);
}

}  // namespace
}  // namespace iif
