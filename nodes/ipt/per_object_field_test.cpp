#include "ipt/per_object_field.h"

#include <gtest/gtest.h>

#include "ipt/constant_field_testing.h"

using namespace iif;
using namespace iif::ipt;
using iif::ipt::test_support::ConstantField;

TEST(PerObjectFitField, AppliesTransformsAndRoundTrips) {
  ConstantField::register_kind();
  register_per_object_fit_kind();
  std::vector<double> t = FitParams::identity(2, MonotoneCrf()).object;
  t[16 + 0] = 2.0;   // object 1: red doubled
  t[16 + 13] = 0.1;  // roughness + 0.1
  t[16 + 15] = 1.0;  // metallic + 1 -> clamped to 1
  auto f = std::make_shared<PerObjectFitField>(std::make_shared<ConstantField>(), t);
  Vec3f pts[3] = {Vec3f(0), Vec3f(1), Vec3f(2)};
  int32_t obj[3] = {0, 1, -1};
  MaterialSample s[3];
  f->query(0, pts, obj, 3, s);
  EXPECT_FLOAT_EQ(s[0].albedo.x, 0.5f);
  EXPECT_FLOAT_EQ(s[1].albedo.x, 1.0f);
  EXPECT_FLOAT_EQ(s[1].roughness, 0.7f);
  EXPECT_FLOAT_EQ(s[1].metallic, 1.0f);
  EXPECT_FLOAT_EQ(s[2].albedo.x, 0.5f);
  Writer w;
  f->serialize(w);
  Reader r(w.buffer());
  auto g = MaterialField::deserialize(r);
  EXPECT_EQ(g->kind(), "per_object_fit");
  MaterialSample s2[3];
  g->query(0, pts, obj, 3, s2);
  EXPECT_FLOAT_EQ(s2[1].albedo.x, 1.0f);
  EXPECT_EQ(g->content_hash(), f->content_hash());
}
