// The "ngp" MaterialField: queries match the model's heads, and a serialise / deserialise round
// trip through MaterialField's kind registry reproduces it bit for bit; corrupt bytes are a
// FormatError, never a crash.
#include "learn/ngp_field.h"

#include <gtest/gtest.h>

#include "core/rng.h"

namespace iif {
namespace {

NgpModel small_model() {
  HashGridConfig c;
  c.levels = 4;
  c.log2_table = 8;
  c.base_resolution = 2;
  NgpModel m(c, SceneCube::from_bounds(-2.0f, 3.0f), 5);
  Pcg32 rng(1, 1);
  for (float& p : m.grid.params()) p = rng.uniform() - 0.5f;
  m.mlp.refresh_transposes();
  return m;
}

TEST(NgpField, QueryAndRoundTrip) {
  NgpField f(small_model());
  EXPECT_EQ(f.kind(), "ngp");
  std::vector<Vec3f> pts = {{0, 0, 0}, {1, -1, 2}, {2.9f, 2.9f, -1.9f}, {100, 100, 100}};
  std::vector<MaterialSample> a(pts.size()), b(pts.size());
  f.query(-1, pts.data(), nullptr, pts.size(), a.data());
  std::vector<PredictedLaplace> pred(pts.size());
  f.model().predict(pts.data(), pts.size(), pred.data());
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(a[i].albedo.y, pred[i].mu[1]);
    EXPECT_EQ(a[i].roughness, pred[i].mu[3]);
    EXPECT_EQ(a[i].metallic_scale, pred[i].b[4]);
    EXPECT_GE(a[i].roughness, 0.02f);
  }
  Writer w;
  f.serialize(w);
  Reader r(w.buffer());
  auto g = MaterialField::deserialize(r);
  ASSERT_EQ(g->kind(), "ngp");
  g->query(0, pts.data(), nullptr, pts.size(), b.data());
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(a[i].albedo, b[i].albedo);
    EXPECT_EQ(a[i].albedo_scale, b[i].albedo_scale);
    EXPECT_EQ(a[i].roughness, b[i].roughness);
  }
  EXPECT_EQ(f.content_hash(), g->content_hash());
  // Truncated bytes: a clean FormatError.
  auto bytes = w.buffer();
  bytes.resize(bytes.size() / 2);
  Reader bad(bytes);
  EXPECT_THROW(MaterialField::deserialize(bad), FormatError);
  // A header claiming a 34 GB table with empty arrays: FormatError before any allocation.
  Writer h;
  h.str("ngp");
  h.pod<int32_t>(64);
  h.pod<int32_t>(26);
  h.pod<int32_t>(16);
  h.pod<float>(1.3f);
  h.pod<float>(0.0f);
  h.pod<float>(1.0f);
  h.vec(std::vector<float>{});
  h.vec(std::vector<float>{});
  Reader hr(h.buffer());
  EXPECT_THROW(MaterialField::deserialize(hr), FormatError);
}

}  // namespace
}  // namespace iif
