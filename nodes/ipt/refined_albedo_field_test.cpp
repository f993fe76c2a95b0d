#include "ipt/refined_albedo_field.h"

#include <gtest/gtest.h>

#include "ipt/constant_field_testing.h"

using namespace iif;
using namespace iif::ipt;
using iif::ipt::test_support::ConstantField;

TEST(RefinedAlbedoField, CorrectsPerObjectCellAndRoundTrips) {
  ConstantField::register_kind();
  register_albedo_refined_kind();
  CellGrid g;
  g.origin = Vec3f(0);
  g.cell_size = 0.5f;
  uint64_t k0, k1, k2;
  ASSERT_TRUE(g.key(0, Vec3f(0.1f, 0.1f, 0.1f), k0));
  ASSERT_TRUE(g.key(1, Vec3f(0.1f, 0.1f, 0.1f), k1));  // same voxel, other object
  ASSERT_TRUE(g.key(0, Vec3f(0.6f, 0.1f, 0.1f), k2));
  EXPECT_NE(k0, k1);
  EXPECT_NE(k0, k2);
  uint64_t bad;
  EXPECT_FALSE(g.key(0, Vec3f(-0.1f, 0, 0), bad));
  EXPECT_FALSE(g.key(-1, Vec3f(0.1f), bad));
  std::vector<std::pair<uint64_t, Vec3f>> c = {{k0, Vec3f(0.1f, -0.5f, 0.0f)}, {k2, Vec3f(0.9f, 0.0f, 0.0f)}};
  std::sort(c.begin(), c.end(), [](auto& a, auto& b) { return a.first < b.first; });
  std::vector<uint64_t> cells;
  std::vector<Vec3f> delta;
  for (auto& [k, d] : c) cells.push_back(k), delta.push_back(d);
  auto f = std::make_shared<RefinedAlbedoField>(std::make_shared<ConstantField>(), g, cells, delta);

  Vec3f pts[4] = {Vec3f(0.2f, 0.3f, 0.4f), Vec3f(0.2f, 0.3f, 0.4f), Vec3f(0.7f, 0.2f, 0.2f), Vec3f(0.2f)};
  int32_t obj[4] = {0, 1, 0, -1};
  MaterialSample s[4];
  f->query(0, pts, obj, 4, s);
  EXPECT_FLOAT_EQ(s[0].albedo.x, 0.6f);
  EXPECT_FLOAT_EQ(s[0].albedo.y, 0.0f);  // 0.4 - 0.5 clamped
  EXPECT_FLOAT_EQ(s[0].albedo.z, 0.3f);
  EXPECT_FLOAT_EQ(s[0].roughness, 0.6f);
  EXPECT_FLOAT_EQ(s[0].metallic, 0.2f);
  EXPECT_FLOAT_EQ(s[1].albedo.x, 0.5f);  // object 1 has no correction in that voxel
  EXPECT_FLOAT_EQ(s[2].albedo.x, 1.0f);  // 0.5 + 0.9 clamped
  EXPECT_FLOAT_EQ(s[3].albedo.x, 0.5f);  // unknown object

  Writer w;
  f->serialize(w);
  Reader r(w.buffer());
  auto back = MaterialField::deserialize(r);
  EXPECT_EQ(back->kind(), "albedo_refined");
  EXPECT_EQ(back->content_hash(), f->content_hash());
  MaterialSample s2[4];
  back->query(0, pts, obj, 4, s2);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(s2[i].albedo.x, s[i].albedo.x);
}

TEST(RefinedAlbedoField, RejectsUnsortedCells) {
  CellGrid g;
  EXPECT_THROW(RefinedAlbedoField(std::make_shared<ConstantField>(), g, {5, 3}, {Vec3f(0), Vec3f(0)}), std::invalid_argument);
  EXPECT_THROW(RefinedAlbedoField(std::make_shared<ConstantField>(), g, {1}, {}), std::invalid_argument);
}
