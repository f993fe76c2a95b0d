#include "render/gbuffer.h"

#include <algorithm>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "render/test_meshes.h"

namespace iif {
namespace {

// A camera at the origin looking down +z at a wall z = 2 (object 0) with a box in front (object 1).
struct WallScene {
  Mesh mesh;
  WallScene(bool flip_wall) {
    if (flip_wall)
      test_meshes::add_quad(mesh, {-5, -5, 2}, {0, 10, 0}, {10, 0, 0}, 0);  // normal -z
    else
      test_meshes::add_quad(mesh, {-5, -5, 2}, {10, 0, 0}, {0, 10, 0}, 0);  // normal +z (away from the camera)
    test_meshes::add_box(mesh, {-0.2f, -0.2f, 1.0f}, {0.2f, 0.2f, 1.4f}, 1);
  }
};

Camera front_camera(int w = 40, int h = 30) {
  Camera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 40;
  c.cx = w / 2.0f;
  c.cy = h / 2.0f;
  return c;  // identity pose: at the origin, looking along +z
}

TEST(GBuffer, PixelCentreHitsPositionsNormalsAndIds) {
  for (bool flip : {false, true}) {
    WallScene s(flip);
    RayScene rs(s.mesh);
    Camera cam = front_camera();
    GBuffer g = render_gbuffer(rs, cam, 1, false, 0);
    ASSERT_EQ(g.samples.size(), size_t(40 * 30));
    // The centre pixels see the box's front face at z = 1.
    const GSample& c = g.at(20, 15);
    ASSERT_TRUE(c.valid());
    EXPECT_EQ(c.object, 1);
    EXPECT_NEAR(c.position.z, 1.0f, 1e-5f);
    EXPECT_NEAR(c.normal.z, -1.0f, 1e-6f);  // faces the camera
    // A corner pixel sees the wall; its position is on the pixel-centre ray.
    const GSample& w = g.at(0, 0);
    ASSERT_TRUE(w.valid());
    EXPECT_EQ(w.object, 0);
    EXPECT_NEAR(w.position.z, 2.0f, 1e-5f);
    Ray r = cam.ray(0.5f, 0.5f);
    EXPECT_NEAR(w.position.x, r.dir.x / r.dir.z * 2.0f, 1e-4f);
    EXPECT_NEAR(w.position.y, r.dir.y / r.dir.z * 2.0f, 1e-4f);
    EXPECT_NEAR(w.normal.z, -1.0f, 1e-6f) << "wall wound " << (flip ? "towards" : "away from") << " the camera";
    EXPECT_EQ(s.mesh.object_id[size_t(w.prim)], 0);
    // Every hit normal faces the camera ray.
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        const GSample& q = g.at(x, y);
        if (q.valid()) {
          ASSERT_LT(dot(q.normal, cam.ray(x + 0.5f, y + 0.5f).dir), 0.0f);
        }
      }
  }
}

TEST(GBuffer, MissesAreInvalid) {
  Mesh m;
  test_meshes::add_quad(m, {-0.1f, -0.1f, 2}, {0.2f, 0, 0}, {0, 0.2f, 0}, 0);
  RayScene rs(m);
  GBuffer g = render_gbuffer(rs, front_camera(), 1, false, 0);
  EXPECT_FALSE(g.at(0, 0).valid());
  EXPECT_EQ(g.at(0, 0).object, -1);
  EXPECT_TRUE(g.at(20, 15).valid());
}

TEST(GBuffer, JitteredSamplesAreDeterministicAndInsideThePixel) {
  WallScene s(false);
  RayScene rs(s.mesh);
  Camera cam = front_camera(33, 17);
  GBuffer a = render_gbuffer(rs, cam, 4, true, 99);
  GBuffer b;
  tbb::task_arena one(1);
  one.execute([&] { b = render_gbuffer(rs, cam, 4, true, 99); });
  ASSERT_EQ(a.samples.size(), size_t(33 * 17 * 4));
  ASSERT_EQ(a.spp, 4);
  for (size_t i = 0; i < a.samples.size(); ++i) {
    ASSERT_EQ(a.samples[i].prim, b.samples[i].prim);
    ASSERT_EQ(a.samples[i].position, b.samples[i].position);
  }
  GBuffer c = render_gbuffer(rs, cam, 4, true, 100);
  int differ = 0;
  for (size_t i = 0; i < a.samples.size(); ++i) differ += !(a.samples[i].position == c.samples[i].position);
  EXPECT_GT(differ, int(a.samples.size() / 2));
  // Wall samples of pixel (0, 0) project back inside that pixel.
  for (int k = 0; k < 4; ++k) {
    const GSample& q = a.at(0, 0, k);
    ASSERT_TRUE(q.valid());
    Vec2f uv;
    ASSERT_TRUE(cam.project(q.position, uv));
    EXPECT_GE(uv.x, 0.0f);
    EXPECT_LT(uv.x, 1.0f + 1e-4f);
    EXPECT_GE(uv.y, 0.0f);
    EXPECT_LT(uv.y, 1.0f + 1e-4f);
  }
}

TEST(GBuffer, StratifiedSamplesOnePerCellOfTheGrid) {
  WallScene s(false);
  RayScene rs(s.mesh);
  Camera cam = front_camera(12, 9);
  const int m = 3;
  GBuffer g = render_gbuffer(rs, cam, m * m, SubpixelPattern::Stratified, 7);
  ASSERT_EQ(g.spp, m * m);
  for (int y : {0, 4, 8})
    for (int x : {0, 5, 11}) {
      std::vector<int> count(size_t(m * m), 0);
      for (int k = 0; k < m * m; ++k) {
        const GSample& q = g.at(x, y, k);
        ASSERT_TRUE(q.valid());
        Vec2f uv;
        ASSERT_TRUE(cam.project(q.position, uv));
        // Sample k lies in cell (k % m, k / m) of the pixel's m x m grid.
        const float cu = (uv.x - float(x)) * m, cv = (uv.y - float(y)) * m;
        EXPECT_NEAR(cu, float(k % m) + 0.5f, 0.5f + 1e-3f) << "pixel " << x << "," << y << " sample " << k;
        EXPECT_NEAR(cv, float(k / m) + 0.5f, 0.5f + 1e-3f) << "pixel " << x << "," << y << " sample " << k;
        int ci = std::clamp(int(cu), 0, m - 1), cj = std::clamp(int(cv), 0, m - 1);
        ++count[size_t(cj * m + ci)];
      }
      for (int c : count) EXPECT_EQ(c, 1);
    }
}

TEST(GBuffer, RowTracerMatchesTheBufferAndRejectsBadSampling) {
  WallScene s(false);
  RayScene rs(s.mesh);
  Camera cam = front_camera(10, 6);
  for (SubpixelPattern p : {SubpixelPattern::Centre, SubpixelPattern::Uniform, SubpixelPattern::Stratified}) {
    GBuffer g = render_gbuffer(rs, cam, 4, p, 3);
    std::vector<GSample> row(size_t(cam.width) * 4);
    trace_gbuffer_row(rs, cam, 2, 4, p, 3, row.data());
    for (int x = 0; x < cam.width; ++x)
      for (int k = 0; k < 4; ++k) ASSERT_EQ(row[size_t(x) * 4 + k].position, g.at(x, 2, k).position) << to_string(p);
  }
  // The bool overload is the uniform pattern (and the centre one for spp 1 without jitter).
  GBuffer u = render_gbuffer(rs, cam, 4, true, 3), v = render_gbuffer(rs, cam, 4, SubpixelPattern::Uniform, 3);
  for (size_t i = 0; i < u.samples.size(); ++i) ASSERT_EQ(u.samples[i].position, v.samples[i].position);
  EXPECT_THROW(render_gbuffer(rs, cam, 8, SubpixelPattern::Stratified, 0), std::invalid_argument);
  EXPECT_THROW(render_gbuffer(rs, cam, 0, SubpixelPattern::Uniform, 0), std::invalid_argument);
  EXPECT_EQ(parse_subpixel_pattern("stratified"), SubpixelPattern::Stratified);
  EXPECT_THROW(parse_subpixel_pattern("halton"), std::invalid_argument);
}

TEST(GBuffer, SerialisationRoundTrip) {
  WallScene s(false);
  RayScene rs(s.mesh);
  GBuffers gb;
  gb.views.push_back(render_gbuffer(rs, front_camera(8, 6), 1, false, 0));
  gb.views.push_back(render_gbuffer(rs, front_camera(5, 4), 2, true, 1));
  Writer w;
  gb.serialize(w);
  Reader r(w.buffer());
  auto back = GBuffers::deserialize(r);
  ASSERT_EQ(back->views.size(), 2u);
  EXPECT_EQ(back->views[1].spp, 2);
  EXPECT_EQ(back->views[1].samples.size(), gb.views[1].samples.size());
  EXPECT_EQ(back->content_hash(), gb.content_hash());
  auto bytes = w.buffer();
  bytes.resize(bytes.size() - 5);
  Reader truncated(bytes);
  EXPECT_THROW(GBuffers::deserialize(truncated), FormatError);
}

}  // namespace
}  // namespace iif
