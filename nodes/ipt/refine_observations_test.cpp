#include "ipt/refine_observations.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/image.h"
#include "ipt/albedo_refine.h"
#include "ipt/constant_field_testing.h"
#include "ipt/refined_albedo_field.h"

using namespace iif;
using namespace iif::ipt;
using iif::ipt::test_support::ConstantField;
using iif::ipt::test_support::constant_sample;

namespace {

constexpr int kSize = 16;  // one 16 x 16 view of the unit square z = 0; pixels x >= 8 show object 1
float pixel_coord(int x) { return (float(x) + 0.5f) / kSize; }
// Irradiance varies linearly over the square (so bilinear interpolation between training pixels is exact).
Vec3f true_D(int x, int y) { return Vec3f(0.2f + 0.02f * x, 0.25f + 0.01f * y, 0.3f); }

struct Fixture {
  Scene scene;
  GBuffers gb;
  TransportCache cache;
  CellGrid grid;

  // truth(x, y): the albedo the HDR image is rendered with (L = a D).
  template <class Truth>
  Fixture(Truth truth, float cell_size) {
    scene.mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    scene.mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
    scene.mesh.object_id = {0, 1};
    scene.mesh.object_names = {"left", "right"};
    scene.ldr = false;
    View v;
    v.camera.width = v.camera.height = kSize;
    v.camera.c2w.m[3] = 0.5f, v.camera.c2w.m[7] = 0.5f, v.camera.c2w.m[11] = -2.0f;
    v.image = Image(kSize, kSize, 3);
    GBuffer g;
    g.width = g.height = kSize;
    g.samples.resize(size_t(kSize) * kSize);
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        GSample& s = g.samples[size_t(y) * kSize + x];
        s.position = Vec3f(pixel_coord(x), pixel_coord(y), 0);
        s.normal = Vec3f(0, 0, -1);
        s.prim = x < 8 ? 0 : 1;
        s.object = x < 8 ? 0 : 1;
        const Vec3f a = truth(x, y), D = true_D(x, y);
        set_rgb(v.image, x, y, Vec3f(a.x * D.x, a.y * D.y, a.z * D.z));
      }
    scene.views.push_back(v);
    gb.views.push_back(g);
    // Cache on the stride-2 grid (offset 1), two roughness levels, no specular light.
    cache.levels = {0.02f, 1.0f};
    cache.stride = 2;
    cache.object_specular = {1, 1};
    for (int y = 1; y < kSize; y += 2)
      for (int x = 1; x < kSize; x += 2) {
        const GSample& s = g.at(x, y);
        cache.pixels.push_back({0, uint16_t(x), uint16_t(y)});
        cache.object.push_back(s.object);
        cache.prim.push_back(s.prim);
        cache.position.push_back(s.position);
        cache.cos_view.push_back(1.0f);
        cache.sees_emitter.push_back(0);
        std::vector<float> values(size_t(cache_floats(2)), 0.0f);
        const Vec3f D = true_D(x, y);
        values[0] = D.x, values[1] = D.y, values[2] = D.z;
        cache.data.resize(cache.data.size() + values.size());
        cache.set(cache.pixels.size() - 1, values.data());
      }
    grid = refine_grid(scene.mesh, cell_size);
  }
};

}  // namespace

TEST(RefineObservations, InterpolatesTheCacheWithinAnObjectOnly) {
  Fixture f([](int, int) { return Vec3f(0.5f); }, 1.0f / 8);
  ConstantField field(constant_sample(Vec3f(0.5f), 1.0f, 0.0f));
  ObservationCounts n;
  auto obs = gather_observations(f.scene, f.gb, f.cache, field, f.grid, ObservationOptions{}, n);
  ASSERT_EQ(obs.size(), size_t(kSize) * kSize);
  EXPECT_EQ(n.no_cache, 0u);
  for (const auto& ob : obs) {
    // Recover the pixel from the observation's value (a = 0.5 everywhere): L = 0.5 D.
    const int x = int(std::lround((ob.observed.x / 0.5f - 0.2f) / 0.02f));
    const int y = int(std::lround((ob.observed.y / 0.5f - 0.25f) / 0.01f));
    Vec3f want = true_D(x, y);
    // Pixel 8 (object 1) lies between training pixels 7 (object 0) and 9: only 9 is used. Pixel 0
    // and row 0 lie before the grid's first pixel: the nearest one is used.
    if (x == 8) want.x = true_D(9, y).x;
    if (x == 0) want.x = true_D(1, y).x;
    if (y == 0) want.y = true_D(x, 1).y;
    EXPECT_NEAR(ob.coef.x, want.x, 2e-3) << x << "," << y;
    EXPECT_NEAR(ob.coef.y, want.y, 2e-3) << x << "," << y;
    EXPECT_NEAR(ob.rest.x, 0.0f, 1e-6f);
  }
}

TEST(RefineObservations, CacheModeUsesTrainingPixelsAndSubsetsAreSeeded) {
  Fixture f([](int, int) { return Vec3f(0.5f); }, 1.0f / 8);
  ConstantField field(constant_sample(Vec3f(0.5f), 1.0f, 0.0f));
  ObservationOptions o;
  o.all_pixels = false;
  ObservationCounts n;
  EXPECT_EQ(gather_observations(f.scene, f.gb, f.cache, field, f.grid, o, n).size(), 64u);
  o.all_pixels = true;
  o.pixel_fraction = 0.5;
  o.seed = 4;
  ObservationCounts n1, n2, n3;
  auto a = gather_observations(f.scene, f.gb, f.cache, field, f.grid, o, n1);
  auto b = gather_observations(f.scene, f.gb, f.cache, field, f.grid, o, n2);
  o.seed = 5;
  auto c = gather_observations(f.scene, f.gb, f.cache, field, f.grid, o, n3);
  EXPECT_GT(a.size(), 90u);
  EXPECT_LT(a.size(), 166u);
  ASSERT_EQ(a.size(), b.size());
  bool differs = a.size() != c.size();
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].cell, b[i].cell);
    EXPECT_EQ(a[i].observed.x, b[i].observed.x);
    if (!differs && (a[i].cell != c[i].cell || a[i].observed.x != c[i].observed.x)) differs = true;
  }
  EXPECT_TRUE(differs);
}

TEST(RefineObservations, SkippedObjectsAndViewsGiveNoObservations) {
  Fixture f([](int, int) { return Vec3f(0.5f); }, 1.0f / 8);
  ConstantField field(constant_sample(Vec3f(0.5f), 1.0f, 0.0f));
  ObservationOptions o;
  o.object_skipped = {0, 1};
  ObservationCounts n;
  EXPECT_EQ(gather_observations(f.scene, f.gb, f.cache, field, f.grid, o, n).size(), size_t(kSize) * kSize / 2);
  EXPECT_EQ(n.skipped_object, size_t(kSize) * kSize / 2);
  o.view_used = {0};
  EXPECT_TRUE(gather_observations(f.scene, f.gb, f.cache, field, f.grid, o, n).empty());
}

// End to end on the analytic scene: a checker the constant input cannot represent, one cell per
// 2 x 2 pixels; observations -> per-cell solve -> field gives back the checker.
TEST(RefineObservations, RefinedFieldRecoversTheChecker) {
  ConstantField::register_kind();
  auto truth = [](int x, int y) {
    return ((x / 2 + y / 2) % 2) ? Vec3f(0.8f, 0.7f, 0.2f) : Vec3f(0.15f, 0.3f, 0.6f);
  };
  Fixture f(truth, 1.0f / 8);
  auto field = std::make_shared<ConstantField>(constant_sample(Vec3f(0.5f), 1.0f, 0.0f));
  ObservationCounts n;
  auto obs = gather_observations(f.scene, f.gb, f.cache, *field, f.grid, ObservationOptions{}, n);
  RefineOptions ro;
  ro.ldr = false;
  ro.lambda = 1e-6;
  ro.min_observations = 4;
  RefineResult r = refine_cells(obs, MonotoneCrf(), ro);
  EXPECT_EQ(r.cells_refined, 64u);
  RefinedAlbedoField refined(field, f.grid, r.cells, r.delta);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const GSample& s = f.gb.views[0].at(x, y);
      MaterialSample m;
      refined.query(0, &s.position, &s.object, 1, &m);
      const Vec3f t = truth(x, y);
      // The cache's half floats (~1e-3 relative) bound the error, except in the cells of pixels
      // 0 and 8, which read their neighbour's D (before the grid / across the object border).
      const float tol = (x <= 1 || x == 8 || x == 9) ? 0.06f : 3e-3f;
      EXPECT_NEAR(m.albedo.x, t.x, tol) << x << "," << y;
      EXPECT_NEAR(m.albedo.z, t.z, tol) << x << "," << y;
    }
}
