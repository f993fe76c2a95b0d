// FIPT/IRIS/IIF loader: a scene folder is written by the test (fipt_fixture.h), loaded, and
// checked; then each kind of bad input is produced and the error must name the file and say
// what is wrong.
#include "scene/fipt_loader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>

#include <tbb/task_arena.h>

#include "core/image_io.h"
#include "scene/fipt_fixture.h"
#include "scene/load_test_util.h"

namespace fs = std::filesystem;
using namespace iif;
using namespace iif::scene;
using iif::scene::testing::FiptFixture;

namespace {

using iif::scene::testing::error_of;

std::string load_error(const fs::path& root, const LoadOptions& opt = {}) {
  return error_of([&] {
    LoadReport rep;
    load_fipt(root, opt, rep);
  });
}

Mat4 rotation_pose(float ax, float ay, float az, Vec3f t) {
  // R = Rz(az) Ry(ay) Rx(ax)
  float cx = std::cos(ax), sx = std::sin(ax), cy = std::cos(ay), sy = std::sin(ay), cz = std::cos(az), sz = std::sin(az);
  float R[3][3] = {{cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx},
                   {sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx},
                   {-sy, cy * sx, cy * cx}};
  Mat4 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = R[i][j];
  m(0, 3) = t.x;
  m(1, 3) = t.y;
  m(2, 3) = t.z;
  return m;
}

}  // namespace

TEST(FiptLoader, LoadsHdrSceneWithTruthIdsAndCrf) {
  FiptFixture fx("hdr");
  fx.write_all();
  LoadReport rep;
  auto s = load_fipt(fx.root, {}, rep);
  EXPECT_FALSE(s->ldr);
  ASSERT_EQ(s->views.size(), 3u);
  EXPECT_EQ(s->mesh.object_names, (std::vector<std::string>{"floor", "wall"}));
  EXPECT_EQ(s->mesh.triangles.size(), 4u);
  EXPECT_EQ(s->mesh.object_id, (std::vector<int32_t>{0, 0, 1, 1}));
  const View& v = s->views[2];
  EXPECT_EQ(v.name, "002_0001");
  EXPECT_EQ(v.camera.width, 8);
  EXPECT_EQ(v.camera.height, 6);
  EXPECT_NEAR(v.camera.fx, 7.0f, 1e-4f);
  EXPECT_NEAR(v.camera.fy, 7.0f, 1e-4f);
  EXPECT_EQ(v.camera.cx, 4.0f);
  EXPECT_EQ(v.camera.cy, 3.0f);
  EXPECT_EQ(v.exposure, 1.0f);  // HDR: no exposure
  Image expect = fx.view_image(2);
  ASSERT_TRUE(v.image.same_size(expect));
  for (size_t k = 0; k < expect.data.size(); ++k) ASSERT_FLOAT_EQ(v.image.data[k], expect.data[k]);
  ASSERT_EQ(v.object_index.size(), 48u);
  EXPECT_EQ(v.object_index[3], -1);            // top row: background
  EXPECT_EQ(v.object_index[8 + 1], 0);         // left half
  EXPECT_EQ(v.object_index[8 * 5 + 7], 1);     // right half
  EXPECT_TRUE(s->has_truth());
  EXPECT_EQ(v.truth.albedo.channels, 3);
  EXPECT_EQ(v.truth.roughness.channels, 1);
  EXPECT_FLOAT_EQ(v.truth.albedo.at(1, 1, 0), 0.75f);
  EXPECT_FLOAT_EQ(v.truth.roughness.at(4, 4), 0.5f);
  ASSERT_EQ(s->truth_crf.curve[2].size(), 1024u);
  EXPECT_NEAR(s->truth_crf.curve[2][512], std::pow(512.0f / 1023.0f, 1.0f / 2.2f), 1e-6f);
  EXPECT_EQ(s->root, fx.root);
  // Every file read is reported (for the fingerprint and provenance).
  EXPECT_GE(rep.files.size(), 1u + 1u + 3u + 2u + 3u + 12u);
}

TEST(FiptLoader, CameraProjectsKnownPointsAsTheFileConventionSays) {
  FiptFixture fx("proj");
  fx.width = 64;
  fx.height = 48;
  fx.focal = 50.0;
  fx.views = 2;
  std::vector<Mat4> poses{rotation_pose(0.3f, -0.7f, 0.2f, {0.5f, -1.0f, 2.0f}),
                          rotation_pose(-1.1f, 2.5f, 0.9f, {-2.0f, 0.3f, 0.7f})};
  fx.write_obj();
  fx.write_transforms(2, poses);
  fx.write_images();
  LoadReport rep;
  auto s = load_fipt(fx.root, {}, rep);
  const float W = 64, H = 48, f = 50;
  for (int i = 0; i < 2; ++i) {
    const Camera& cam = s->views[i].camera;
    const Mat4& m = poses[i];
    // Points placed in front of the file camera: q in file camera space, P = R q + t.
    for (Vec3f q : {Vec3f{0.1f, -0.2f, 3.0f}, Vec3f{-0.5f, 0.4f, 1.5f}, Vec3f{0.0f, 0.0f, 2.0f}}) {
      Vec3f P = m.transform_point(q);
      // The file's ray through (u, v) is (-(u - W/2)/f, -(v - H/2)/f, 1): solve for (u, v).
      float u = W / 2 - f * q.x / q.z, v = H / 2 - f * q.y / q.z;
      Vec2f uv;
      ASSERT_TRUE(cam.project(P, uv));
      EXPECT_NEAR(uv.x, u, 1e-3f);
      EXPECT_NEAR(uv.y, v, 1e-3f);
      // And the ray through that pixel position passes through P.
      Ray r = cam.ray(u, v);
      Vec3f to = P - r.origin;
      EXPECT_NEAR(length(cross(to, r.dir)) / length(to), 0.0f, 1e-5f);
      EXPECT_GT(dot(to, r.dir), 0.0f);
    }
    // Pixel (32, 24)'s centre is at (32.5, 24.5): half a pixel off the principal point.
    Vec2f uv;
    ASSERT_TRUE(cam.project(m.transform_point({0, 0, 5}), uv));
    EXPECT_NEAR(uv.x, 32.0f, 1e-4f);
    EXPECT_NEAR(uv.y, 24.0f, 1e-4f);
  }
}

TEST(FiptLoader, LoadsLdrWithExposures) {
  FiptFixture fx("ldr");
  fx.ldr = true;
  fx.write_all();
  LoadReport rep;
  auto s = load_fipt(fx.root, {}, rep);
  EXPECT_TRUE(s->ldr);
  EXPECT_FLOAT_EQ(s->views[0].exposure, 0.5f);
  EXPECT_FLOAT_EQ(s->views[2].exposure, 1.0f);
  Image expect = fx.view_image(1);
  for (size_t k = 0; k < expect.data.size(); ++k)
    ASSERT_FLOAT_EQ(s->views[1].image.data[k], float(quantize8(expect.data[k])) / 255.0f);
  EXPECT_TRUE(rep.warnings.empty());
}

// An LDR scene that also carries its HDR renders in train/ImageHDR/ (our generator's and
// bench/cycles/' layout): auto and ldr read the PNGs, hdr reads the EXRs beside them.
TEST(FiptLoader, HdrFromImageHdrBesideLdrPngs) {
  FiptFixture fx("ldr_and_hdr");
  fx.ldr = true;
  fx.write_all();
  std::filesystem::create_directories(fx.train() / "ImageHDR");
  for (int i = 0; i < fx.views; ++i) {
    Image im = fx.view_image(i);
    for (float& v : im.data) v *= 3.0f;  // radiance above 1: not what the PNGs hold
    write_image(fx.train() / "ImageHDR" / (fipt_view_name(i) + ".exr"), im);
  }
  LoadReport rep;
  EXPECT_TRUE(load_fipt(fx.root, {}, rep)->ldr);
  LoadOptions hdr;
  hdr.images = ImageKind::Hdr;
  auto s = load_fipt(fx.root, hdr, rep);
  EXPECT_FALSE(s->ldr);
  EXPECT_EQ(s->views[1].exposure, 1.0f);
  Image expect = fx.view_image(1);
  for (size_t k = 0; k < expect.data.size(); ++k) ASSERT_FLOAT_EQ(s->views[1].image.data[k], 3.0f * expect.data[k]);
  EXPECT_FALSE(s->truth_crf.curve[0].empty());  // the response still comes from Image/cam/crf.npy
  auto files = fipt_input_files(fx.root);
  EXPECT_NE(std::find(files.begin(), files.end(), fx.train() / "ImageHDR" / "000_0001.exr"), files.end());
}

TEST(FiptLoader, LdrWithoutExposureWarnsAndUsesOne) {
  FiptFixture fx("ldr_noexp");
  fx.ldr = true;
  fx.write_obj();
  fx.write_transforms();
  fx.write_images();
  LoadReport rep;
  auto s = load_fipt(fx.root, {}, rep);
  EXPECT_EQ(s->views[1].exposure, 1.0f);
  ASSERT_EQ(rep.warnings.size(), 1u);
  EXPECT_HAS(rep.warnings[0], "exposure.npy");
  EXPECT_FALSE(s->has_truth());
  EXPECT_TRUE(s->views[0].object_index.empty());  // no IndexMA: derived by ray casting downstream
}

TEST(FiptLoader, ObjectsFromMaterialsMaxViewsAndNoTruth) {
  FiptFixture fx("mat");
  fx.write_all();
  LoadOptions opt;
  opt.object_from = ObjectFrom::Material;
  opt.max_views = 2;
  opt.load_truth = false;
  LoadReport rep;
  auto s = load_fipt(fx.root, opt, rep);
  EXPECT_EQ(s->mesh.object_names, (std::vector<std::string>{"grey", "red"}));
  EXPECT_EQ(s->views.size(), 2u);
  EXPECT_FALSE(s->has_truth());
  EXPECT_TRUE(s->truth_crf.empty());
}

TEST(FiptLoader, ScaleDownAveragesBlocksAndScalesIntrinsics) {
  FiptFixture fx("scale");
  fx.write_all();
  LoadOptions opt;
  opt.scale_down = 2;
  LoadReport rep;
  auto s = load_fipt(fx.root, opt, rep);
  const View& v = s->views[1];
  EXPECT_EQ(v.camera.width, 4);
  EXPECT_EQ(v.camera.height, 3);
  EXPECT_NEAR(v.camera.fx, 3.5f, 1e-4f);
  EXPECT_EQ(v.camera.cx, 2.0f);
  EXPECT_EQ(v.camera.cy, 1.5f);
  Image full = fx.view_image(1);
  for (int c = 0; c < 3; ++c) {
    float avg = (full.at(2, 2, c) + full.at(3, 2, c) + full.at(2, 3, c) + full.at(3, 3, c)) / 4;
    EXPECT_FLOAT_EQ(v.image.at(1, 1, c), avg);
  }
  ASSERT_EQ(v.object_index.size(), 12u);
  EXPECT_EQ(v.object_index[0], -1);    // block of two background and two object-0 pixels: tie -> smaller id
  EXPECT_EQ(v.object_index[4 + 1], 0);  // rows 2-3, columns 2-3: all object 0
  EXPECT_EQ(v.object_index[4 + 3], 1);
  EXPECT_EQ(v.truth.albedo.width, 4);
  // The scaled camera still sees a world point where the full camera does, at half the pixel position.
  LoadReport rep2;
  auto full_scene = load_fipt(fx.root, {}, rep2);
  Vec3f P{0.2f, 0.1f, 0.3f};
  Vec2f a, b;
  ASSERT_TRUE(full_scene->views[1].camera.project(P, a));
  ASSERT_TRUE(v.camera.project(P, b));
  EXPECT_NEAR(b.x, a.x / 2, 1e-4f);
  EXPECT_NEAR(b.y, a.y / 2, 1e-4f);
}

// ---- Bad input: every error names the file and the problem. ----

TEST(FiptLoaderErrors, MissingFiles) {
  FiptFixture fx("missing");
  fx.write_all();
  fs::remove(fx.root / "scene.obj");
  auto msg = load_error(fx.root);
  EXPECT_HAS(msg, (fx.root / "scene.obj").string() + ": file not found");
  fx.write_obj();
  fs::remove(fx.train() / "transforms.json");
  msg = load_error(fx.root);
  EXPECT_HAS(msg, (fx.train() / "transforms.json").string() + ": file not found");
  fx.write_transforms();
  fs::remove(fx.train() / "BaseCol" / "001_0001.exr");
  msg = load_error(fx.root);
  EXPECT_HAS(msg, (fx.train() / "BaseCol" / "001_0001.exr").string() + ": file not found");
  EXPECT_EQ(load_error(fx.root / "nope"), (fx.root / "nope").string() + ": scene folder not found");
}

TEST(FiptLoaderErrors, UnreadableFiles) {
  FiptFixture fx("unreadable");
  fx.write_all();
  std::ofstream(fx.train() / "Image" / "001_0001.exr") << "this is not an EXR";
  auto msg = load_error(fx.root);
  EXPECT_HAS(msg, "001_0001.exr");
  fx.write_images();
  std::ofstream(fx.train() / "transforms.json") << "{\"camera_angle_x\": 0.5, \"frames\": [";
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "transforms.json: invalid JSON");
  std::ofstream(fx.train() / "transforms.json") << "{\"frames\": []}";
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "transforms.json: missing number 'camera_angle_x'");
  std::ofstream(fx.train() / "Image" / "cam" / "exposure.npy") << "garbage";
  fx.write_transforms();
  fx.ldr = true;
  fx.write_images();
  LoadOptions ldr;
  ldr.images = ImageKind::Ldr;
  msg = load_error(fx.root, ldr);
  EXPECT_HAS(msg, "exposure.npy: not a .npy file");
}

TEST(FiptLoaderErrors, FrameCountMismatch) {
  FiptFixture fx("count");
  fx.write_all();
  fs::remove(fx.train() / "Image" / "002_0001.exr");
  auto msg = load_error(fx.root);
  EXPECT_HAS(msg, (fx.train() / "Image").string() + ": frame count mismatch: 2 .exr images, but");
  EXPECT_HAS(msg, "has 3 frames");
  fx.write_images();
  fx.write_transforms(4);
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "frame count mismatch: 3 .exr images");
  fx.write_transforms(3);
  fx.ldr = true;
  fx.write_images();
  fx.write_exposure(2);
  LoadOptions ldr;
  ldr.images = ImageKind::Ldr;
  msg = load_error(fx.root, ldr);
  EXPECT_HAS(msg, "exposure.npy: frame count mismatch: 2 exposures");
}

TEST(FiptLoaderErrors, ResolutionMismatchBetweenFolders) {
  FiptFixture fx("res");
  fx.write_all();
  write_image(fx.train() / "IndexMA" / "001_0001.exr", Image(4, 6, 1));
  auto msg = load_error(fx.root);
  EXPECT_HAS(msg, (fx.train() / "IndexMA" / "001_0001.exr").string() + ": resolution mismatch: 4x6, but");
  EXPECT_HAS(msg, "Image/001_0001.exr is 8x6");
  fx.write_index();
  write_image(fx.train() / "Roughness" / "000_0001.exr", Image(8, 5, 1));
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "Roughness/000_0001.exr: resolution mismatch: 8x5");
  fx.write_truth();
  write_image(fx.train() / "Image" / "002_0001.exr", Image(9, 6, 3));
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "Image/002_0001.exr: resolution mismatch: 9x6, but");
}

TEST(FiptLoaderErrors, NanInExrRefusedOrSanitised) {
  FiptFixture fx("nan");
  fx.write_all();
  Image im = fx.view_image(1);
  im.at(2, 3, 1) = std::numeric_limits<float>::quiet_NaN();
  im.at(5, 0, 0) = std::numeric_limits<float>::infinity();
  write_image(fx.train() / "Image" / "001_0001.exr", im);
  auto msg = load_error(fx.root);
  EXPECT_HAS(msg, "Image/001_0001.exr: 2 NaN/Inf values");
  LoadOptions opt;
  opt.nan_policy = NanPolicy::Sanitize;
  LoadReport rep;
  auto s = load_fipt(fx.root, opt, rep);
  EXPECT_EQ(rep.sanitized_values, 2u);
  ASSERT_EQ(rep.warnings.size(), 1u);
  EXPECT_HAS(rep.warnings[0], "replaced 2 NaN/Inf values by 0");
  EXPECT_EQ(s->views[1].image.at(2, 3, 1), 0.0f);
  EXPECT_EQ(s->views[1].image.at(5, 0, 0), 0.0f);
  EXPECT_FLOAT_EQ(s->views[1].image.at(2, 3, 0), fx.view_image(1).at(2, 3, 0));
}

TEST(FiptLoaderErrors, ObjectIdsOutOfRange) {
  FiptFixture fx("ids");
  fx.write_all();
  Image m = fx.index_map();
  m.at(6, 4) = 5;
  write_image(fx.train() / "IndexMA" / "002_0001.exr", m);
  auto msg = load_error(fx.root);
  EXPECT_HAS(msg, "IndexMA/002_0001.exr: object id out of range: pixel (6, 4) holds 5");
  EXPECT_HAS(msg, "the mesh has 2 objects");
  m.at(6, 4) = 0.5f;
  write_image(fx.train() / "IndexMA" / "002_0001.exr", m);
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "not an integer object id");
  fx.write_index();
  std::ofstream(fx.train() / "IndexMA" / "object_ids.txt") << "0 1\n0 7\n0 1\n";
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "object_ids.txt: line 2: object id out of range: 7");
  // index_offset shifts the written ids (e.g. Blender passes with 0 = background).
  fx.write_index();
  LoadOptions opt;
  opt.index_offset = 1;
  LoadReport rep;
  auto s = load_fipt(fx.root, opt, rep);
  EXPECT_EQ(s->views[0].object_index[8 + 1], -1);
  EXPECT_EQ(s->views[0].object_index[8 + 7], 0);
}

TEST(FiptLoaderErrors, EmptyMeshAndDegenerateTriangles) {
  FiptFixture fx("mesh");
  fx.write_all();
  fx.write_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  auto msg = load_error(fx.root);
  EXPECT_HAS(msg, "scene.obj: empty mesh");
  // One good triangle, one with a repeated vertex, one with three collinear vertices.
  fs::remove_all(fx.train() / "IndexMA");
  fx.write_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\no a\nf 1 2 3\nf 1 1 2\nf 1 2 4\n");
  LoadReport rep;
  auto s = load_fipt(fx.root, {}, rep);
  EXPECT_EQ(s->mesh.triangles.size(), 1u);
  EXPECT_EQ(rep.degenerate_triangles, 2u);
  ASSERT_FALSE(rep.warnings.empty());
  EXPECT_HAS(rep.warnings.back(), "scene.obj: dropped 2 degenerate triangles");
  fx.write_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\no a\nf 1 1 2\n");
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "scene.obj: empty mesh (all 1 triangles are degenerate)");
  // The IndexMA maps hold ids 0 and 1; with one object that is out of range.
  fx.write_index();
  fx.write_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\no a\nf 1 2 3\n");
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "object id out of range");
}

TEST(FiptLoaderErrors, BadPoses) {
  FiptFixture fx("pose");
  fx.write_all();
  Mat4 nan_pose = FiptFixture::default_pose(1);
  nan_pose(1, 3) = std::numeric_limits<float>::quiet_NaN();
  // nlohmann writes NaN as null: the entry is then not a number.
  fx.write_transforms(3, {FiptFixture::default_pose(0), nan_pose});
  auto msg = load_error(fx.root);
  EXPECT_HAS(msg, "transforms.json: frame 1: transform_matrix entry is not a number");
  Mat4 scaled = FiptFixture::default_pose(0);
  for (int i = 0; i < 3; ++i) scaled(i, i) *= 1.1f;
  fx.write_transforms(3, {scaled});
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "transforms.json: frame 0: pose rotation is not orthonormal");
  Mat4 singular = FiptFixture::default_pose(0);
  for (int i = 0; i < 3; ++i) singular(i, 2) = 0;
  fx.write_transforms(3, {FiptFixture::default_pose(0), FiptFixture::default_pose(1), singular});
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "frame 2: pose rotation is singular");
  Mat4 mirror = FiptFixture::default_pose(0);
  mirror(0, 0) = 1;  // det -1
  fx.write_transforms(3, {mirror});
  msg = load_error(fx.root);
  EXPECT_HAS(msg, "frame 0: pose rotation is a reflection");
}

TEST(FiptLoader, InputFilesCoverWhatTheLoaderReads) {
  FiptFixture fx("files");
  fx.write_all();
  LoadReport rep;
  load_fipt(fx.root, {}, rep);
  auto listed = fipt_input_files(fx.root);
  for (const auto& f : rep.files)
    EXPECT_NE(std::find(listed.begin(), listed.end(), f), listed.end()) << f << " read but not fingerprinted";
  Hash128 before = fingerprint_files(listed);
  npy::write<float>(fx.train() / "Image" / "cam" / "exposure.npy", {3}, {1.f, 2.f, 3.f});
  EXPECT_NE(fingerprint_files(fipt_input_files(fx.root)), before);
}

TEST(FiptLoader, ParallelLoadIsIdenticalToOneThreadAndReportsInViewOrder) {
  FiptFixture fx("threads");
  fx.views = 9;
  fx.write_all();
  LoadReport one, many;
  std::shared_ptr<Scene> a;
  tbb::task_arena arena(1);
  arena.execute([&] { a = load_fipt(fx.root, {}, one); });
  auto b = load_fipt(fx.root, {}, many);
  EXPECT_EQ(a->content_hash(), b->content_hash());
  EXPECT_EQ(one.files, many.files);
  // An error in two views is the lower view's, as a sequential loop would report.
  fs::remove(fx.train() / "Metallic" / "007_0001.exr");
  fs::remove(fx.train() / "Metallic" / "003_0001.exr");
  EXPECT_HAS(load_error(fx.root), "Metallic/003_0001.exr: file not found");
}
