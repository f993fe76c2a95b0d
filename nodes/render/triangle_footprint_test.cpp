#include "render/triangle_footprint.h"

#include <vector>

#include <gtest/gtest.h>

#include "core/rng.h"
#include "render/test_meshes.h"

namespace iif {
namespace {

// A room of random triangles around the origin, some in front of, some behind and some through
// the camera planes of the cameras below.
Mesh random_triangles(int n, uint64_t seed) {
  Mesh m;
  Pcg32 rng(seed, 1);
  m.object_names = {"tris"};
  for (int i = 0; i < n; ++i) {
    const Vec3f c{rng.uniform() * 6 - 3, rng.uniform() * 6 - 3, rng.uniform() * 6 - 3};
    const float size = 0.05f + rng.uniform() * (i % 7 == 0 ? 4.0f : 0.6f);  // every 7th a large one
    const uint32_t base = uint32_t(m.positions.size());
    for (int k = 0; k < 3; ++k)
      m.positions.push_back(c + Vec3f{rng.uniform() - 0.5f, rng.uniform() - 0.5f, rng.uniform() - 0.5f} * size);
    m.triangles.push_back({base, base + 1, base + 2});
    m.object_id.push_back(0);
  }
  return m;
}

std::vector<Camera> cameras() {
  return {test_meshes::look_at({0, 0, 0}, {0, 0, 1}, {0, -1, 0}, 48, 36, 1.2f),
          test_meshes::look_at({2.5f, -1, 0.5f}, {-1, 0.5f, 0}, {0, -1, 0}, 40, 30, 1.6f),
          test_meshes::look_at({-1, 2, -2.5f}, {0.5f, 0, 1}, {0, 0, 1}, 33, 21, 0.6f)};
}

bool inside(const PixelMask& m, int x, int y) { return m.on[size_t(y) * size_t(m.width) + size_t(x)] != 0; }

// The property the emission maps rely on: no sub-pixel ray outside a triangle's footprint hits it.
TEST(TriangleFootprint, EveryHitOnATriangleLiesInItsFootprint) {
  const Mesh mesh = random_triangles(300, 7);
  RayScene rays(mesh);
  int hits_checked = 0, cut = 0, none = 0;
  size_t covered = 0, image = 0;
  for (const Camera& cam : cameras()) {
    std::vector<PixelMask> fp;
    const Mat4 w2c = cam.c2w.rigid_inverse();
    for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
      fp.push_back(triangle_footprint(mesh, cam, {t}));
      int in_front = 0;
      for (uint32_t v : mesh.triangles[t]) in_front += w2c.transform_point(mesh.positions[v]).z > 0;
      cut += in_front == 1 || in_front == 2;  // the camera plane cuts it
      none += fp.back().pixels() == 0;
      covered += fp.back().pixels();
      image += size_t(cam.width) * cam.height;
    }
    for (int y = 0; y < cam.height; ++y) {
      std::vector<GSample> row(size_t(cam.width) * 16);
      trace_gbuffer_row(rays, cam, y, 16, SubpixelPattern::Stratified, 3, row.data());
      for (int x = 0; x < cam.width; ++x)
        for (int s = 0; s < 16; ++s) {
          const GSample& g = row[size_t(x) * 16 + s];
          if (!g.valid()) continue;
          ++hits_checked;
          ASSERT_TRUE(inside(fp[size_t(g.prim)], x, y)) << "triangle " << g.prim << " hit at pixel " << x << ", " << y;
        }
    }
  }
  EXPECT_GT(hits_checked, 10000);
  // The case mix the test is meant to have, and footprints far smaller than the images.
  EXPECT_GT(cut, 10);
  EXPECT_GT(none, 0);
  EXPECT_LT(double(covered), 0.5 * double(image));
}

TEST(TriangleFootprint, BehindNoneThroughTheEyeAllCutItsFrontPartInFrontExact) {
  const Camera cam = test_meshes::look_at({0, 0, 0}, {0, 0, 1}, {0, -1, 0}, 40, 30, 1.0f);
  Mesh m;
  m.object_names = {"t"};
  auto add = [&](Vec3f a, Vec3f b, Vec3f c) {
    const uint32_t base = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), {a, b, c});
    m.triangles.push_back({base, base + 1, base + 2});
    m.object_id.push_back(0);
    return uint32_t(m.triangles.size() - 1);
  };
  const uint32_t behind = add({-1, -1, -2}, {1, -1, -2}, {0, 1, -1});
  const uint32_t through = add({-1, 0, -1}, {1, 0, -1}, {0, 0, 3});  // its plane y = 0 holds the eye
  const uint32_t cut = add({-1, 0.5f, -1}, {1, 0.5f, -1}, {0, 0.5f, 3});  // the plane y = 0.5 is cut
  const uint32_t front = add({0, 0, 2}, {0.2f, 0, 2}, {0, 0.1f, 2});
  EXPECT_EQ(triangle_footprint(m, cam, {behind}).pixels(), 0u);
  EXPECT_EQ(triangle_footprint(m, cam, {through}).pixels(), size_t(40 * 30));
  // The part of `cut` in front of the camera is the floor's strip below the horizon: the lower
  // rows (v > 15 + pad), none above, and pixels a camera ray through them hits it at.
  const PixelMask below = triangle_footprint(m, cam, {cut});
  RayScene cut_rays(m);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      Hit h = cut_rays.intersect(cam.ray(x + 0.5f, y + 0.5f));
      if (h.valid && h.prim == cut) {
        EXPECT_TRUE(inside(below, x, y)) << x << ", " << y;
      }
      if (y < 14) {
        EXPECT_FALSE(inside(below, x, y)) << x << ", " << y;
      }
    }
  EXPECT_GT(below.pixels(), 0u);
  EXPECT_LT(below.pixels(), size_t(40 * 30));
  const PixelMask s = triangle_footprint(m, cam, {front});
  // Vertices at pixels (20, 15), (20 + f 0.1, 15), (20, 15 + f 0.05) with f = fx: a right triangle.
  // A pixel is in iff its square grown by one pixel meets it (checked here the brute-force way:
  // the grown square [x - 1, x + 2) x [y - 1, y + 2) against the triangle's three half-planes).
  const double u1 = 20 + cam.fx * 0.1, v1 = 15 + cam.fy * 0.05;
  size_t expected = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      const double x0 = x - 1.0, x1 = x + 2.0, y0 = y - 1.0, y1 = y + 2.0;
      // Separating axes: u, v, and the hypotenuse (u - 20) / (u1 - 20) + (v - 15) / (v1 - 15) <= 1.
      const bool meets = x1 > 20 && x0 <= u1 && y1 > 15 && y0 <= v1 &&
                         (x0 - 20) / (u1 - 20) + (y0 - 15) / (v1 - 15) <= 1;
      expected += meets;
      EXPECT_EQ(inside(s, x, y), meets) << "pixel " << x << ", " << y;
    }
  EXPECT_EQ(s.pixels(), expected);
  EXPECT_LT(expected, size_t(8 * 6));  // tighter than its padded bounding box (8 x 6 pixels)
  // Several triangles: the union; an index past the mesh is no triangle.
  EXPECT_EQ(triangle_footprint(m, cam, {front, behind, 99}).pixels(), s.pixels());
  EXPECT_EQ(triangle_footprint(m, cam, {front, through}).pixels(), size_t(40 * 30));
}

// trace_view_runs gives each pixel the samples trace_view_rows gives it, bit for bit, also for a
// sample count whose rows do not split into whole ray packets at every pixel (9).
TEST(TraceViewRuns, SamplesEqualTheWholeRowTrace) {
  const Mesh mesh = random_triangles(40, 11);
  RayScene rays(mesh);
  const Camera cam = cameras()[1];
  for (int spp : {1, 9, 16}) {
    SubpixelSampling sampling;
    sampling.spp = spp;
    sampling.pattern = spp == 1 ? SubpixelPattern::Centre : SubpixelPattern::Stratified;
    sampling.seed = 5;
    std::vector<GSample> full(size_t(cam.width) * cam.height * spp);
    trace_view_rows(rays, cam, sampling, 2, [&](int y, const GSample* row) {
      std::copy(row, row + size_t(cam.width) * spp, full.begin() + ptrdiff_t(size_t(y) * cam.width * spp));
    });
    PixelMask mask(cam.width, cam.height);
    Pcg32 rng(uint64_t(spp), 2);
    for (size_t i = 0; i < mask.on.size(); ++i) mask.on[i] = (i / size_t(cam.width)) % 5 != 0 && rng.uniform() < 0.4f;
    std::vector<int> traced(mask.on.size(), 0);
    trace_view_runs(rays, cam, sampling, 2, mask, [&](int y, int x0, int x1, const GSample* row) {
      ASSERT_LT(x0, x1);
      // A maximal run: its neighbours are not in the mask.
      ASSERT_TRUE(x0 == 0 || !mask.on[size_t(y) * cam.width + x0 - 1]);
      ASSERT_TRUE(x1 == cam.width || !mask.on[size_t(y) * cam.width + x1]);
      for (int x = x0; x < x1; ++x) {
        traced[size_t(y) * cam.width + x]++;
        for (int s = 0; s < spp; ++s) {
          const GSample& got = row[size_t(x - x0) * spp + s];
          const GSample& want = full[(size_t(y) * cam.width + x) * spp + s];
          ASSERT_EQ(got.prim, want.prim) << "spp " << spp << " pixel " << x << ", " << y;
          ASSERT_EQ(got.position.x, want.position.x);
          ASSERT_EQ(got.position.y, want.position.y);
          ASSERT_EQ(got.position.z, want.position.z);
          ASSERT_EQ(got.normal.z, want.normal.z);
        }
      }
    });
    for (size_t i = 0; i < mask.on.size(); ++i) ASSERT_EQ(traced[i], int(mask.on[i])) << "pixel " << i;
  }
  EXPECT_THROW(trace_view_runs(rays, cam, SubpixelSampling{}, 0, PixelMask(3, 3), [](int, int, int, const GSample*) {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace iif
