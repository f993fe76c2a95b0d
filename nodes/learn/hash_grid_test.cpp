// Hash grid: layout (dense vs hashed levels), the spatial hash, trilinear interpolation against
// an independent evaluation, and the backward pass against finite differences.
#include "learn/hash_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.h"

namespace iif {
namespace {

HashGridConfig small_config() {
  HashGridConfig c;
  c.levels = 6;
  c.log2_table = 10;
  c.base_resolution = 4;
  c.per_level_scale = 1.5f;
  return c;
}

TEST(HashGrid, DefaultLayoutDenseCoarseLevelsAndInit) {
  HashGrid g(HashGridConfig{}, 0);
  ASSERT_EQ(g.levels().size(), 32u);
  EXPECT_EQ(g.output_dim(), 64);
  int dense = 0;
  for (const auto& l : g.levels()) {
    dense += l.dense;
    if (l.dense) EXPECT_LE(uint64_t(l.resolution) * l.resolution * l.resolution, 1u << 19);
    else EXPECT_EQ(l.entries, 1u << 19);
  }
  // scales 16·1.3^l; (floor(s)+2)^3 <= 2^19 holds for s <= 78.6: levels 0..6
  EXPECT_EQ(dense, 7);
  EXPECT_NEAR(g.levels()[5].scale, 16.0 * std::pow(1.3, 5), 1e-3);
  float lo = 1, hi = -1;
  for (float p : g.params()) lo = std::min(lo, p), hi = std::max(hi, p);
  EXPECT_GE(lo, -1e-4f);
  EXPECT_LE(hi, 1e-4f);
  EXPECT_LT(lo, -9e-5f);
  EXPECT_GT(hi, 9e-5f);
}

TEST(HashGrid, CornerIndicesFollowThePublishedHash) {
  HashGridConfig c = small_config();
  c.base_resolution = 100;  // every level hashed (101^3 > 1024)
  HashGrid g(c, 1);
  const auto& lv = g.levels()[0];
  ASSERT_FALSE(lv.dense);
  uint32_t idx[8];
  float w[8];
  const Vec3f x(0.123f, 0.456f, 0.789f);
  HashGrid::corners(lv, g.table_mask(), x, idx, w);
  const uint32_t X = uint32_t(std::floor(x.x * lv.scale)), Y = uint32_t(std::floor(x.y * lv.scale)),
                 Z = uint32_t(std::floor(x.z * lv.scale));
  EXPECT_EQ(idx[0], (X ^ (Y * 2654435761u) ^ (Z * 805459861u)) % 1024u);
  EXPECT_EQ(idx[7], ((X + 1) ^ ((Y + 1) * 2654435761u) ^ ((Z + 1) * 805459861u)) % 1024u);
  float sum = 0;
  for (float v : w) sum += v;
  EXPECT_NEAR(sum, 1.0f, 1e-6f);
}

TEST(HashGrid, DenseLevelIsExactTrilinearInterpolationOfAFunction) {
  // Fill a dense level with a linear function of the vertex coordinates: trilinear
  // interpolation reproduces a linear function exactly.
  HashGridConfig c = small_config();
  c.levels = 1;
  HashGrid g(c, 2);
  const auto& lv = g.levels()[0];
  ASSERT_TRUE(lv.dense);
  const uint32_t R = lv.resolution;
  for (uint32_t z = 0; z < R; ++z)
    for (uint32_t y = 0; y < R; ++y)
      for (uint32_t x = 0; x < R; ++x) {
        const size_t e = x + R * (y + R * z);
        g.params()[2 * e] = 0.5f * x - 0.25f * y + 2.0f * z;
        g.params()[2 * e + 1] = 1.0f;
      }
  Pcg32 rng(4, 4);
  for (int i = 0; i < 50; ++i) {
    Vec3f p(rng.uniform(), rng.uniform(), rng.uniform());
    float out[2];
    g.encode(&p, 1, out);
    const float s = lv.scale;
    EXPECT_NEAR(out[0], 0.5f * p.x * s - 0.25f * p.y * s + 2.0f * p.z * s, 1e-4f);
    EXPECT_NEAR(out[1], 1.0f, 1e-5f);
  }
  // Boundary and non-finite inputs stay inside the table.
  Vec3f edge[3] = {{1, 1, 1}, {0, 0, 0}, {std::nanf(""), INFINITY, -INFINITY}};
  float out[6];
  g.encode(edge, 3, out);
  for (float v : out) EXPECT_TRUE(std::isfinite(v));
}

TEST(HashGrid, BackwardMatchesFiniteDifferencesOnEveryLevel) {
  HashGridConfig c = small_config();
  HashGrid g(c, 5);
  Pcg32 rng(6, 6);
  for (float& p : g.params()) p = rng.uniform() - 0.5f;
  const int n = 7, dim = g.output_dim();
  std::vector<Vec3f> x(n);
  for (auto& p : x) p = Vec3f(rng.uniform(), rng.uniform(), rng.uniform());
  std::vector<float> dout(size_t(n) * dim);
  for (float& d : dout) d = rng.uniform() - 0.5f;
  auto loss = [&] {
    std::vector<float> f(size_t(n) * dim);
    g.encode(x.data(), n, f.data());
    double v = 0;
    for (size_t i = 0; i < f.size(); ++i) v += double(f[i]) * dout[i];
    return v;
  };
  std::vector<float> grad(g.num_params(), 0.0f);
  g.backward(x.data(), n, dout.data(), grad.data());
  // The encoding is linear in the table: FD is exact up to rounding. Check touched entries and a
  // sample of untouched ones.
  int checked = 0;
  for (size_t i = 0; i < g.num_params(); i += (grad[i] != 0.0f ? 1 : 37)) {
    const float p0 = g.params()[i];
    g.params()[i] = p0 + 1e-2f;
    const double lp = loss();
    g.params()[i] = p0 - 1e-2f;
    const double lm = loss();
    g.params()[i] = p0;
    EXPECT_NEAR(grad[i], (lp - lm) / 2e-2, 1e-3) << "param " << i;
    ++checked;
  }
  EXPECT_GT(checked, 100);
  // The lazy optimiser's bitmap marks exactly the non-zero gradient entries.
  std::vector<uint64_t> touched((g.num_params() + 63) / 64, 0);
  std::vector<float> grad2(g.num_params(), 0.0f);
  g.backward(x.data(), n, dout.data(), grad2.data(), touched.data());
  EXPECT_EQ(grad, grad2);
  for (size_t i = 0; i < g.num_params(); ++i)
    if (grad[i] != 0.0f) {
      EXPECT_TRUE((touched[i / 64] >> (i % 64)) & 1) << i;
    }
}

}  // namespace
}  // namespace iif
