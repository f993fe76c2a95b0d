#include "synth/room.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "render/ray_scene.h"
#include "synth/cameras.h"
#include "synth/dataset.h"
#include "synth/mesh_builder.h"

namespace iif::synth {
namespace {

// Volume enclosed by a closed, outward-wound mesh (divergence theorem): sum of signed
// tetrahedron volumes. Wrong winding gives a negative value, holes a wrong one.
double enclosed_volume(const Mesh& m) {
  double v = 0;
  for (const auto& t : m.triangles) {
    const Vec3f &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    v += dot(a, cross(b, c)) / 6.0;
  }
  return v;
}

TEST(MeshBuilder, ClosedShapesEncloseTheirAnalyticVolume) {
  MeshBuilder b;
  b.begin_object("box");
  b.add_box({1, 2, 3}, {2, 4, 3.5f});
  EXPECT_EQ(b.mesh().triangles.size(), 12u);
  EXPECT_NEAR(enclosed_volume(b.mesh()), 1.0 * 2.0 * 0.5, 1e-5);

  MeshBuilder c;
  c.begin_object("cylinder");
  const int seg = 24;
  c.add_cylinder({0.5f, -0.2f, 1}, 0.3f, 0.7f, seg);
  double polygon_area = 0.5 * seg * 0.09 * std::sin(2 * M_PI / seg);  // inscribed polygon
  EXPECT_NEAR(enclosed_volume(c.mesh()), polygon_area * 0.7, 1e-5);

  MeshBuilder s;
  s.begin_object("sphere");
  s.add_sphere({0.1f, 0.2f, 0.3f}, 0.5f, 48, 96);
  double v = enclosed_volume(s.mesh());
  EXPECT_NEAR(v, 4.0 / 3.0 * M_PI * 0.125, 0.01 * 4.0 / 3.0 * M_PI * 0.125);  // inscribed: slightly less
  EXPECT_LT(v, 4.0 / 3.0 * M_PI * 0.125);
}

TEST(MeshBuilder, FaceMaskDropsFacesAndObjectsGetIds) {
  MeshBuilder b;
  int32_t a = b.begin_object("a");
  b.add_box({0, 0, 0}, {1, 1, 1}, kNoBottom);
  int32_t c = b.begin_object("c");
  auto tris = b.add_box_face({0, 0, 0}, {1, 1, 1}, kZNeg);
  EXPECT_EQ(a, 0);
  EXPECT_EQ(c, 1);
  const Mesh& m = b.mesh();
  EXPECT_EQ(m.triangles.size(), 12u);
  for (size_t t = 0; t < 10; ++t) EXPECT_EQ(m.object_id[t], 0);
  for (uint32_t t : tris) {
    EXPECT_EQ(m.object_id[t], 1);
    const auto& tri = m.triangles[t];
    Vec3f n = cross(m.positions[tri[1]] - m.positions[tri[0]], m.positions[tri[2]] - m.positions[tri[0]]);
    EXPECT_LT(n.z, 0);  // the bottom face points down
  }
}

TEST(Room, HasTheRequiredContent) {
  SynthRoom room = make_room(0);
  const Mesh& m = room.mesh;
  ASSERT_GE(m.num_objects(), 20u);
  ASSERT_EQ(m.object_id.size(), m.triangles.size());
  std::vector<int> tris_per_object(m.num_objects(), 0);
  for (int32_t id : m.object_id) {
    ASSERT_GE(id, 0);
    ASSERT_LT(size_t(id), m.num_objects());
    ++tris_per_object[size_t(id)];
  }
  for (size_t o = 0; o < m.num_objects(); ++o) EXPECT_GT(tris_per_object[o], 0) << m.object_names[o];
  std::set<std::string> names(m.object_names.begin(), m.object_names.end());
  EXPECT_EQ(names.size(), m.num_objects()) << "object names must be unique (one `o` group each)";

  int emitters = 0, metals = 0, glossy_dielectrics = 0;
  for (size_t o = 0; o < m.num_objects(); ++o) {
    const PatternSpec& s = room.materials->specs()[o];
    emitters += room.objects[o].emitter;
    metals += s.metallic >= 0.99f;
    glossy_dielectrics += s.metallic == 0 && std::max(s.roughness, s.roughness_b) <= 0.1f;
  }
  EXPECT_GE(emitters, 3);  // two ceiling panels and a lamp
  EXPECT_GE(metals, 1);
  EXPECT_GE(glossy_dielectrics, 1);
  EXPECT_FALSE(room.emitters.empty());
  EXPECT_EQ(room.emitters.triangles.size(), room.emitters.radiance.size());
  for (size_t i = 0; i < room.emitters.triangles.size(); ++i)
    EXPECT_EQ(room.triangle_emission[room.emitters.triangles[i]], room.emitters.radiance[i]);

  for (const Vec3f& p : m.positions) {
    EXPECT_GE(p.x, room.room_lo.x - 1e-4f);
    EXPECT_LE(p.x, room.room_hi.x + 1e-4f);
    EXPECT_GE(p.y, room.room_lo.y - 1e-4f);
    EXPECT_LE(p.y, room.room_hi.y + 1e-4f);
    EXPECT_GE(p.z, room.room_lo.z - 1e-4f);
    EXPECT_LE(p.z, room.room_hi.z + 1e-4f);
  }
}

TEST(Room, DeterministicPerSeed) {
  SynthRoom a = make_room(3), b = make_room(3), c = make_room(4);
  ASSERT_EQ(a.mesh.positions.size(), b.mesh.positions.size());
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.mesh.object_names, c.mesh.object_names);  // same object list for every seed
  EXPECT_NE(a.mesh.positions, c.mesh.positions);
  Vec3f p{0.3f, 0.2f, 0.0f};
  EXPECT_EQ(a.materials->at(p, 0, 0).albedo, b.materials->at(p, 0, 0).albedo);
  EXPECT_NE(a.materials->at(p, 0, 0).albedo, c.materials->at(p, 0, 0).albedo);
}

TEST(Room, ClosedRoomEveryRayHits) {
  SynthRoom room = make_room(1);
  RayScene rays(room.mesh);
  Vec3f c = (room.room_lo + room.room_hi) * 0.5f;
  int misses = 0;
  for (int i = 0; i < 2000; ++i) {
    float z = 1 - 2 * (i + 0.5f) / 2000.0f, phi = 2.3999632f * i, r = std::sqrt(1 - z * z);
    Hit h = rays.intersect({c, {r * std::cos(phi), r * std::sin(phi), z}});
    misses += !h.valid;
  }
  EXPECT_EQ(misses, 0);
}

TEST(Cameras, LookAtFollowsTheOpenCvAndFiptConventions) {
  Vec3f eye{0.5f, -1.0f, 1.5f}, target{2.0f, 1.0f, 0.7f};
  Camera cam = look_at(eye, target, 160, 120, 70.0f);
  EXPECT_EQ(cam.fx, cam.fy);
  EXPECT_EQ(cam.cx, 80.0f);
  EXPECT_EQ(cam.cy, 60.0f);
  Vec2f uv;
  ASSERT_TRUE(cam.project(target, uv));
  EXPECT_NEAR(uv.x, 80.0f, 1e-3f);
  EXPECT_NEAR(uv.y, 60.0f, 1e-3f);
  // A point above the target appears in the upper half (image y grows downwards).
  ASSERT_TRUE(cam.project(target + Vec3f(0, 0, 0.3f), uv));
  EXPECT_LT(uv.y, 60.0f);
  EXPECT_NEAR(2 * std::atan(80.0f / cam.fx), 70.0f * M_PI / 180.0, 1e-5);

  // The FIPT file convention: ray (-(u - W/2)/f, -(v - H/2)/f, 1) rotated by the written c2w.
  Mat4 f = fipt_transform(cam);
  for (Vec2f p : {Vec2f{3.5f, 7.5f}, Vec2f{150.5f, 100.5f}, Vec2f{80, 60}}) {
    Vec3f d_file{-(p.x - 80.0f) / cam.fx, -(p.y - 60.0f) / cam.fx, 1.0f};
    Vec3f world = normalize(f.transform_vector(d_file));
    Ray ours = cam.ray(p.x, p.y);
    EXPECT_NEAR(world.x, ours.dir.x, 1e-5f);
    EXPECT_NEAR(world.y, ours.dir.y, 1e-5f);
    EXPECT_NEAR(world.z, ours.dir.z, 1e-5f);
    EXPECT_EQ(f.translation(), eye);
  }
}

TEST(Cameras, DemoPlacementSeesEveryObjectFromSeveralViews) {
  SynthRoom room = make_room(0);
  RayScene rays(room.mesh);
  RoomPreset demo = preset_by_name("demo");
  CameraPlacementOptions opt;
  opt.views = demo.views;
  opt.width = demo.width;
  opt.height = demo.height;
  opt.fov_x_deg = demo.fov_x_deg;
  auto cams = place_cameras(room, rays, opt, 0);
  ASSERT_EQ(int(cams.size()), demo.views);
  for (const Camera& c : cams) {
    Vec3f e = c.c2w.translation();
    EXPECT_GT(e.x, room.room_lo.x);
    EXPECT_LT(e.x, room.room_hi.x);
    EXPECT_GT(e.z, 0.5f);
  }
  Coverage cov = measure_coverage(rays, cams, room.objects.size(), opt.min_fraction);
  for (size_t o = 0; o < room.objects.size(); ++o)
    EXPECT_GE(cov.views_per_object[o], 2) << room.objects[o].name;
}

// The orbit path: inside the room and clear of the walls, neighbours close together (an
// ellipse step) and turned by a few degrees, every camera looking across the room's centre.
TEST(Cameras, OrbitWalksAroundTheRoomWithOverlappingNeighbours) {
  SynthRoom room = make_room(0);
  CameraPlacementOptions opt;
  opt.views = 48;
  auto cams = orbit_cameras(room, opt);
  ASSERT_EQ(cams.size(), 48u);
  const Vec3f c = 0.5f * (room.room_lo + room.room_hi);
  const float perimeter_bound = 2.0f * kPi * 0.5f * std::max(room.room_hi.x - room.room_lo.x, room.room_hi.y - room.room_lo.y);
  for (size_t i = 0; i < cams.size(); ++i) {
    const Vec3f e = cams[i].c2w.translation();
    for (int k = 0; k < 2; ++k) {
      EXPECT_GT(e[k], room.room_lo[k] + opt.wall_margin) << i;
      EXPECT_LT(e[k], room.room_hi[k] - opt.wall_margin) << i;
    }
    EXPECT_GE(e.z, room.room_lo.z + opt.min_height - 1e-4f);
    EXPECT_LE(e.z, room.room_lo.z + opt.max_height + 1e-4f);
    const Vec3f forward{cams[i].c2w(0, 2), cams[i].c2w(1, 2), cams[i].c2w(2, 2)};
    const Vec3f to_centre{c.x - e.x, c.y - e.y, 0.0f};
    EXPECT_GT(dot(forward, normalize(to_centre)), 0.7f) << i;
    const Camera& n = cams[(i + 1) % cams.size()];
    EXPECT_LT(length(n.c2w.translation() - e), 2.0f * perimeter_bound / 48.0f) << i;
    const Vec3f nf{n.c2w(0, 2), n.c2w(1, 2), n.c2w(2, 2)};
    EXPECT_GT(dot(forward, nf), std::cos(20.0f * kPi / 180.0f)) << i;
  }
}

}  // namespace
}  // namespace iif::synth
