// Baseline MaterialFields: per-view lookup by projection, per-object and voxel means, rendering
// with coverage averaging, and serialisation through the MaterialField kind registry.
#include "fusion/baseline_fields.h"

#include <gtest/gtest.h>

#include "fusion/material_render.h"

namespace iif {
namespace {

// A 4x2 camera at the origin looking down +z, focal 2: pixel (x, y) centre sees direction
// ((x + 0.5 − 2)/2, (y + 0.5 − 1)/2, 1).
Camera test_camera() {
  Camera c;
  c.width = 4, c.height = 2;
  c.fx = c.fy = 2, c.cx = 2, c.cy = 1;
  return c;
}
Vec3f point_of_pixel(int x, int y, float z) { return {(x + 0.5f - 2) / 2 * z, (y + 0.5f - 1) / 2 * z, z}; }

Candidates two_candidates() {
  Candidates c;
  c.K = 2;
  c.views.push_back({4, 2, std::vector<uint8_t>(2 * 4 * 2 * 5)});
  for (int k = 0; k < 2; ++k)
    for (int p = 0; p < 8; ++p) {
      uint8_t* px = &c.views[0].data[(size_t(k) * 8 + p) * 5];
      px[0] = uint8_t(10 * p + k), px[1] = 50, px[2] = uint8_t(100 * k), px[3] = 200, px[4] = uint8_t(k * 255);
    }
  return c;
}

std::shared_ptr<GBuffers> flat_gbuffer(float z, int spp) {
  auto g = std::make_shared<GBuffers>();
  GBuffer b;
  b.width = 4, b.height = 2, b.spp = spp;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x)
      for (int s = 0; s < spp; ++s)
        b.samples.push_back({point_of_pixel(x, y, z), Vec3f(0, 0, -1), (s == 0 || x > 0) ? 0 : -1, x < 2 ? 0 : 1});
  g->views.push_back(b);
  return g;
}

std::shared_ptr<const MaterialField> round_trip(const MaterialField& f) {
  Writer w;
  f.serialize(w);
  Reader r(w.buffer());
  auto out = MaterialField::deserialize(r);
  EXPECT_TRUE(r.at_end());
  return out;
}

TEST(BaselineFields, RawCandidateLooksUpTheProjectedPixel) {
  Scene scene;
  scene.views.resize(1);
  scene.views[0].camera = test_camera();
  auto c = two_candidates();
  auto gp = flat_gbuffer(3.0f, 1);
  const GBuffers& g = *gp;
  PerViewMapsField f;
  f.cameras = {test_camera()};
  f.depth = gbuffer_depths(scene, g);
  f.maps.views = raw_candidate_maps(c, 1).views;
  EXPECT_FLOAT_EQ(f.depth[0].at(2, 1), 3.0f);
  const Vec3f pts[3] = {point_of_pixel(2, 1, 3.0f), point_of_pixel(0, 0, 3.0f), point_of_pixel(1, 1, 9.0f)};
  MaterialSample out[3];
  f.query(0, pts, nullptr, 3, out);
  EXPECT_FLOAT_EQ(out[0].albedo.x, (10 * 6 + 1) / 255.0f);
  EXPECT_FLOAT_EQ(out[1].albedo.x, 1 / 255.0f);
  EXPECT_FLOAT_EQ(out[0].metallic, 1.0f);
  // view -1: the third point is occluded (depth 9 vs 3) in the only view, but still projects in.
  f.query(-1, pts, nullptr, 3, out);
  EXPECT_FLOAT_EQ(out[0].albedo.x, (10 * 6 + 1) / 255.0f);
  EXPECT_FLOAT_EQ(out[2].albedo.x, (10 * 5 + 1) / 255.0f);
  auto back = round_trip(f);
  EXPECT_EQ(back->kind(), "per_view_maps");
  MaterialSample again[3];
  back->query(0, pts, nullptr, 3, again);
  EXPECT_FLOAT_EQ(again[0].albedo.x, out[0].albedo.x);

  // A second camera at the same pose without candidates (an exposure bracket: empty maps) answers
  // from the first, and survives the round trip.
  f.cameras.push_back(test_camera());
  f.depth.push_back(f.depth[0]);
  f.maps.views.push_back(ViewMaps{});
  MaterialSample from_bracket[3];
  f.query(1, pts, nullptr, 3, from_bracket);
  EXPECT_FLOAT_EQ(from_bracket[0].albedo.x, out[0].albedo.x);
  EXPECT_FLOAT_EQ(from_bracket[1].albedo.x, out[1].albedo.x);
  round_trip(f)->query(1, pts, nullptr, 3, again);
  EXPECT_FLOAT_EQ(again[0].albedo.x, out[0].albedo.x);
}

TEST(BaselineFields, PerObjectMeanAveragesAllCandidates) {
  auto c = two_candidates();
  Segments s;
  s.segments = {{0, 0, 4}, {0, 1, 4}};
  s.pixel_segment = {{0, 0, 1, 1, 0, 0, 1, 1}};
  ObjectMeans m = per_object_mean(c, s, 2);
  // object 0: pixels 0,1,4,5 -> red (10p + k): mean of p = 2.5, k = 0.5 -> 25.5
  EXPECT_NEAR(m.objects[0].albedo.x, 25.5f / 255.0f, 1e-6);
  EXPECT_NEAR(m.objects[1].albedo.x, 45.5f / 255.0f, 1e-6);
  EXPECT_NEAR(m.objects[0].metallic, 0.5f, 1e-6);
  PerObjectField f;
  f.means = m;
  auto back = round_trip(f);
  const int32_t objs[2] = {1, -1};
  const Vec3f pts[2];
  MaterialSample out[2];
  back->query(0, pts, objs, 2, out);
  EXPECT_NEAR(out[0].albedo.x, 45.5f / 255.0f, 1e-6);
  EXPECT_NEAR(out[1].albedo.x, 35.5f / 255.0f, 1e-6);  // fallback: mean over all
}

TEST(BaselineFields, VoxelMeanAveragesInsideVoxelsAndFallsBack) {
  auto c = two_candidates();
  Segments s;
  s.segments = {{0, 0, 4}, {0, 1, 4}};
  s.pixel_segment = {{0, 0, 1, 1, 0, 0, 1, 1}};
  auto gp = flat_gbuffer(3.0f, 1);
  const GBuffers& g = *gp;
  // Voxel edge 10: every hit in one voxel -> the mean over all pixels and candidates.
  auto f = voxel_mean(c, s, g, 2, 10.0f);
  ASSERT_EQ(f->keys.size(), 1u);
  MaterialSample out;
  const Vec3f p = point_of_pixel(1, 0, 3.0f);
  f->query(0, &p, nullptr, 1, &out);
  EXPECT_NEAR(out.albedo.x, 35.5f / 255.0f, 1e-6);
  // tiny voxels: each pixel its own voxel
  auto fine = voxel_mean(c, s, g, 2, 0.01f);
  EXPECT_EQ(fine->keys.size(), 8u);
  const Vec3f q = point_of_pixel(3, 1, 3.0f);
  fine->query(0, &q, nullptr, 1, &out);
  EXPECT_NEAR(out.albedo.x, 70.5f / 255.0f, 1e-5);
  // far away: per-object fallback
  const Vec3f far(100, 100, 100);
  const int32_t obj = 0;
  fine->query(0, &far, &obj, 1, &out);
  EXPECT_NEAR(out.albedo.x, 25.5f / 255.0f, 1e-5);
  auto back = round_trip(*fine);
  MaterialSample again;
  back->query(0, &q, nullptr, 1, &again);
  EXPECT_FLOAT_EQ(again.albedo.x, 70.5f / 255.0f);
}

TEST(BaselineFields, RenderAveragesSamplesWithMissesAsZero) {
  PerObjectField f;
  MaterialSample a;
  a.albedo = Vec3f(0.8f);
  a.roughness = 0.4f;
  f.means.objects = {a, a};
  auto gp = flat_gbuffer(3.0f, 2);
  const GBuffers& g = *gp;  // pixel x = 0: one of two samples misses
  MaterialMaps maps = render_material_maps(f, g);
  EXPECT_FLOAT_EQ(maps.views[0].albedo.at(0, 0, 1), 0.4f);
  EXPECT_FLOAT_EQ(maps.views[0].albedo.at(1, 0, 1), 0.8f);
  EXPECT_FLOAT_EQ(maps.views[0].roughness.at(3, 1), 0.4f);
  auto files = material_map_files(maps, {"000_0001"}, false);
  ASSERT_EQ(files.size(), 6u);
  EXPECT_EQ(files[0].path, "maps/albedo/000_0001.exr");
  EXPECT_EQ(files[1].path, "maps/albedo/000_0001.png");
}

TEST(BaselineFields, UnknownKindIsAFormatError) {
  Writer w;
  w.str("no_such_kind");
  Reader r(w.buffer());
  EXPECT_THROW(MaterialField::deserialize(r), FormatError);
}

}  // namespace
}  // namespace iif
