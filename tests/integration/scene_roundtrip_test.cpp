// Round trip: make the `tiny` synthetic scene (nodes/synth) into the FIPT/IIF layout, load it
// with scene.load_fipt's loader, and check counts, cameras and ground truth against the
// generator: the mesh and object names, the pinhole intrinsics from the preset's field of view,
// and the poses — pixel-centre rays of the loaded cameras into the loaded mesh must hit the
// objects the generator wrote to IndexMA (which it computed from its own cameras).
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "render/crf.h"
#include "render/ray_scene.h"
#include "scene/fipt_loader.h"
#include "synth/dataset.h"
#include "synth/room.h"

namespace fs = std::filesystem;
using namespace iif;

namespace {

// ctest runs every TEST in its own process: one TEST makes the scene once and runs the checks.
struct TinyScene {
  fs::path dir = fs::temp_directory_path() / ("iif_roundtrip_" + std::to_string(::getpid()));
  synth::DatasetReport report;
  TinyScene() {
    fs::remove_all(dir);
    report = synth::make_scene("tiny", dir, 0);
  }
  ~TinyScene() { fs::remove_all(dir); }
};

void check_counts_mesh_and_truth(const fs::path& dir_, const synth::DatasetReport& report_) {
  scene::LoadReport rep;
  auto s = scene::load_fipt(dir_, {}, rep);
  const synth::RoomPreset P = synth::preset_by_name("tiny");
  ASSERT_EQ(int(s->views.size()), P.views);
  EXPECT_EQ(report_.views, P.views);
  EXPECT_TRUE(s->ldr);  // the generator's default input is LDR PNG + exposure.npy
  EXPECT_EQ(rep.degenerate_triangles, 0u);
  for (const auto& w : rep.warnings) ADD_FAILURE() << "unexpected warning: " << w;

  // Mesh: the same triangles and objects as the generator's room.
  synth::SynthRoom room = synth::make_room(0);
  EXPECT_EQ(s->mesh.object_names, room.mesh.object_names);
  EXPECT_EQ(int(s->mesh.num_objects()), report_.objects);
  ASSERT_EQ(s->mesh.triangles.size(), room.mesh.triangles.size());
  // scene.obj lists the triangles object by object (stable within an object), vertices with
  // six decimals: compare every corner in that order.
  std::vector<size_t> order(room.mesh.triangles.size());
  for (size_t t = 0; t < order.size(); ++t) order[t] = t;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return room.mesh.object_id[a] < room.mesh.object_id[b]; });
  float worst = 0;
  for (size_t t = 0; t < order.size(); ++t) {
    ASSERT_EQ(s->mesh.object_id[t], room.mesh.object_id[order[t]]);
    for (int k = 0; k < 3; ++k)
      worst = std::max(worst, length(s->mesh.positions[s->mesh.triangles[t][k]] -
                                     room.mesh.positions[room.mesh.triangles[order[t]][k]]));
  }
  EXPECT_LT(worst, 2e-6f);

  // Cameras: f = 0.5 W / tan(0.5 fov_x), principal point at the image centre.
  const float f = 0.5f * float(P.width) / std::tan(0.5f * P.fov_x_deg * kPi / 180.0f);
  for (const View& v : s->views) {
    EXPECT_EQ(v.camera.width, P.width);
    EXPECT_EQ(v.camera.height, P.height);
    EXPECT_NEAR(v.camera.fx, f, 1e-3f * f);
    EXPECT_NEAR(v.camera.fy, f, 1e-3f * f);
    EXPECT_EQ(v.camera.cx, 0.5f * P.width);
    EXPECT_EQ(v.camera.cy, 0.5f * P.height);
    EXPECT_GT(v.exposure, 0.0f);
    ASSERT_EQ(v.object_index.size(), size_t(P.width) * P.height);
    // Ground truth present and in range.
    ASSERT_TRUE(v.truth.albedo.same_size(v.image));
    for (float a : v.truth.albedo.data) ASSERT_TRUE(a >= 0.0f && a <= 1.0f) << a;
    for (float r : v.truth.roughness.data) ASSERT_TRUE(r >= 0.0f && r <= 1.0f) << r;
    // LDR input: bytes / 255.
    for (float x : v.image.data) ASSERT_NEAR(x * 255.0f, std::round(x * 255.0f), 1e-3f);
  }
  EXPECT_TRUE(s->has_truth());
  // The ground-truth CRF is the generator's.
  CrfTable crf = synth::synthetic_crf().table();
  ASSERT_EQ(s->truth_crf.curve[0].size(), crf.curve[0].size());
  for (int c = 0; c < 3; ++c)
    for (size_t k = 0; k < crf.curve[c].size(); k += 97) EXPECT_NEAR(s->truth_crf.curve[c][k], crf.curve[c][k], 1e-6f);
}

void check_cameras_against_index_ma(const fs::path& dir_) {
  scene::LoadReport rep;
  auto s = scene::load_fipt(dir_, {}, rep);
  RayScene rays(s->mesh);
  size_t agree = 0, total = 0;
  for (const View& v : s->views) {
    for (int y = 0; y < v.camera.height; ++y)
      for (int x = 0; x < v.camera.width; ++x) {
        Hit h = rays.intersect(v.camera.ray(x + 0.5f, y + 0.5f));
        int32_t id = h.valid ? s->mesh.object_id[h.prim] : -1;
        agree += id == v.object_index[size_t(y) * v.camera.width + x];
        ++total;
      }
  }
  // Exact up to pixels whose centre ray grazes an object edge (text round-off of the OBJ and
  // transforms.json); a wrong axis convention would agree on a small fraction.
  std::printf("pixel-centre object ids agreeing with IndexMA: %zu of %zu\n", agree, total);
  EXPECT_GT(double(agree) / double(total), 0.99) << agree << " of " << total;
}

void check_scale_down(const fs::path& dir_) {
  scene::LoadOptions opt;
  opt.scale_down = 2;
  opt.max_views = 2;
  scene::LoadReport rep;
  auto s = scene::load_fipt(dir_, opt, rep);
  ASSERT_EQ(s->views.size(), 2u);
  EXPECT_EQ(s->views[1].camera.width, synth::preset_by_name("tiny").width / 2);
  EXPECT_EQ(s->views[1].truth.albedo.width, s->views[1].camera.width);
  EXPECT_EQ(s->views[1].object_index.size(), s->views[1].image.pixels());
}

}  // namespace

TEST(SceneRoundTrip, TinySyntheticSceneLoadsWithItsCountsCamerasAndTruth) {
  TinyScene t;
  {
    SCOPED_TRACE("counts, mesh, intrinsics, truth");
    check_counts_mesh_and_truth(t.dir, t.report);
  }
  {
    SCOPED_TRACE("poses: ray casting reproduces IndexMA");
    check_cameras_against_index_ma(t.dir);
  }
  {
    SCOPED_TRACE("scale_down / max_views");
    check_scale_down(t.dir);
  }
}
