#include "ipt/per_object_field.h"

#include <gtest/gtest.h>

using namespace iif;
using namespace iif::ipt;

namespace {
// A base field for the test: constant material, its own registered kind.
class ConstantField final : public MaterialField {
 public:
  void query(int, const Vec3f*, const int32_t*, size_t n, MaterialSample* out) const override {
    for (size_t i = 0; i < n; ++i) {
      out[i] = MaterialSample{};
      out[i].albedo = Vec3f(0.5f, 0.4f, 0.3f);
      out[i].roughness = 0.6f;
      out[i].metallic = 0.2f;
    }
  }
  std::string kind() const override { return "ipt_test_constant"; }
  void serialize(Writer& w) const override { w.str(kind()); }
  static std::shared_ptr<const MaterialField> load(Reader&) { return std::make_shared<ConstantField>(); }
};
}  // namespace

TEST(PerObjectFitField, AppliesTransformsAndRoundTrips) {
  MaterialField::register_kind("ipt_test_constant", &ConstantField::load);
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
