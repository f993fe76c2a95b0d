// COLMAP sparse model files: COLMAP's own text layout parses, text and binary of one model
// read back identically, poses convert both ways, and each damaged file fails naming the file
// and the entry.
#include "scene/colmap_model.h"
#include "scene/load_test_util.h"

#include <unistd.h>

#include <gtest/gtest.h>

#include <fstream>

namespace fs = std::filesystem;
using namespace iif;
using namespace iif::scene;

namespace {

using iif::scene::testing::error_of;

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() / ("iif_colmap_model_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(path / name) << text; }
};

ColmapModel sample_model() {
  ColmapModel m;
  m.cameras.push_back({3, ColmapModelId::OpenCV, 640, 480, {500.5, 501.25, 320.1, 239.9, -0.1, 0.01, 1e-4, -2e-4}});
  m.cameras.push_back({7, ColmapModelId::SimplePinhole, 32, 24, {30.0, 16.0, 12.0}});
  m.images.push_back({5, {0.7071067811865476, 0.0, 0.7071067811865476, 0.0}, {0.1, -0.2, 3.3}, 3, "a_frame1.jpg"});
  m.images.push_back({2, {0.9238795325112867, 0.3826834323650898, 0.0, 0.0}, {1.0, 2.0, 3.0}, 7, "b.png"});
  m.points = {{1.5f, -2.25f, 3.125f}, {0, 0, 0}};
  return m;
}

std::string load_error(const fs::path& dir) {
  return error_of([&] {
    LoadReport rep;
    read_colmap_model(dir, rep);
  });
}

}  // namespace

TEST(ColmapModel, ReadsTheTextLayoutColmapWrites) {
  TempDir d("text");
  // As COLMAP 3.8's WriteCamerasText / WriteImagesText / WritePoints3DText lay them out.
  d.write("cameras.txt",
          "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
          "# Number of cameras: 2\n1 SIMPLE_RADIAL 160 120 150.5 80 60 -0.02\n2 PINHOLE 64 48 50 51 32 24\n");
  d.write("images.txt",
          "# Image list with two lines of data per image:\n#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
          "#   POINTS2D[] as (X, Y, POINT3D_ID)\n# Number of images: 2, mean observations per image: 1\n"
          "1 1 0 0 0 0.5 0 2 1 000_0001.png\n10.5 20.25 1 30 40 -1\n"
          "2 0.9238795325112867 0 0.3826834323650898 0 0 0 0 2 001_0001.png\n\n");
  d.write("points3D.txt",
          "# 3D point list with one line of data per point:\n#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
          "# Number of points: 1, mean track length: 1\n1 0.25 -0.5 3 200 100 50 0.7 1 0\n");
  LoadReport rep;
  ColmapModel m = read_colmap_model(d.path, rep);
  ASSERT_EQ(m.cameras.size(), 2u);
  EXPECT_EQ(m.cameras[0].model, ColmapModelId::SimpleRadial);
  EXPECT_EQ(m.cameras[0].width, 160u);
  EXPECT_EQ(m.cameras[0].params, (std::vector<double>{150.5, 80, 60, -0.02}));
  ASSERT_EQ(m.images.size(), 2u);
  EXPECT_EQ(m.images[0].name, "000_0001.png");
  EXPECT_EQ(m.images[0].tvec[2], 2.0);
  EXPECT_EQ(m.images[1].camera_id, 2u);
  ASSERT_EQ(m.points.size(), 1u);
  EXPECT_FLOAT_EQ(m.points[0].y, -0.5f);
  EXPECT_EQ(rep.files.size(), 3u);
}

TEST(ColmapModel, TextAndBinaryOfOneModelReadIdentically) {
  TempDir t("txt"), b("bin");
  ColmapModel src = sample_model();
  write_colmap_model(t.path, src, false);
  write_colmap_model(b.path, src, true);
  EXPECT_TRUE(fs::exists(b.path / "images.bin"));
  LoadReport rep;
  ColmapModel mt = read_colmap_model(t.path, rep), mb = read_colmap_model(b.path, rep);
  for (const ColmapModel* m : {&mt, &mb}) {
    ASSERT_EQ(m->cameras.size(), 2u);
    ASSERT_EQ(m->images.size(), 2u);
    ASSERT_EQ(m->points.size(), 2u);
    for (size_t i = 0; i < 2; ++i) {
      EXPECT_EQ(m->cameras[i].id, src.cameras[i].id);
      EXPECT_EQ(m->cameras[i].model, src.cameras[i].model);
      EXPECT_EQ(m->cameras[i].width, src.cameras[i].width);
      EXPECT_EQ(m->cameras[i].params, src.cameras[i].params);  // exact: text keeps 17 digits
      EXPECT_EQ(m->images[i].id, src.images[i].id);
      EXPECT_EQ(m->images[i].qvec, src.images[i].qvec);
      EXPECT_EQ(m->images[i].tvec, src.images[i].tvec);
      EXPECT_EQ(m->images[i].camera_id, src.images[i].camera_id);
      EXPECT_EQ(m->images[i].name, src.images[i].name);
      EXPECT_EQ(m->points[i], src.points[i]);
    }
  }
  // A folder with both prefers the binary files (what COLMAP writes by default).
  write_colmap_model(t.path, src, true);
  ColmapModel both = read_colmap_model(t.path, rep);
  EXPECT_EQ(both.images_file.extension(), ".bin");
}

TEST(ColmapModel, PosesConvertBothWaysAndMatchTheRotationConvention) {
  // q = 90 degrees about camera z: R maps world x onto y. With t = (1, 2, 3), the world origin
  // is at camera (1, 2, 3), and the world point (1, 0, 0) at camera (1, 3, 3).
  const double s = std::sqrt(0.5);
  Mat4 c2w = colmap_cam_to_world({s, 0, 0, s}, {1, 2, 3});
  Mat4 w2c = c2w.rigid_inverse();
  Vec3f a = w2c.transform_point({0, 0, 0}), b = w2c.transform_point({1, 0, 0});
  EXPECT_NEAR(a.x, 1, 1e-6);
  EXPECT_NEAR(a.y, 2, 1e-6);
  EXPECT_NEAR(a.z, 3, 1e-6);
  EXPECT_NEAR(b.x, 1, 1e-6);
  EXPECT_NEAR(b.y, 3, 1e-6);
  EXPECT_NEAR(b.z, 3, 1e-6);
  // Round trip through many rotations, including ones near 180 degrees (the quaternion's w ~ 0).
  for (const auto& q : std::vector<std::array<double, 4>>{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1},
                                                          {0.5, 0.5, -0.5, 0.5}, {0.1, -0.7, 0.7, 0.1}}) {
    std::array<double, 3> t{0.3, -1.7, 2.5}, t2;
    std::array<double, 4> q2;
    double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    colmap_world_to_cam(colmap_cam_to_world(q, t), q2, t2);
    // q and -q are the same rotation: compare up to sign.
    double dot = 0;
    for (int k = 0; k < 4; ++k) dot += q2[k] * q[k] / n;
    EXPECT_NEAR(std::abs(dot), 1.0, 1e-6);
    EXPECT_GE(q2[0], 0.0);  // COLMAP keeps qw >= 0
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(t2[k], t[k], 1e-5);
  }
}

TEST(ColmapModel, DamagedFilesNameTheFileAndTheEntry) {
  TempDir d("bad");
  auto good = [&] { write_colmap_model(d.path, sample_model(), false); };
  good();
  EXPECT_EQ(load_error(d.path), "");

  d.write("cameras.txt", "1 OPENCV_FISHEYEX 10 10 1 2 3 4\n");
  EXPECT_HAS(load_error(d.path), "cameras.txt: line 1 (camera 1): unknown camera model 'OPENCV_FISHEYEX'");
  d.write("cameras.txt", "3 PINHOLE 10 10 1 2 3\n7 SIMPLE_PINHOLE 32 24 30 16 12\n");
  EXPECT_HAS(load_error(d.path), "model PINHOLE takes 4 parameters, got 3");
  d.write("cameras.txt", "3 PINHOLE 10 10 1 2 3 nan\n7 SIMPLE_PINHOLE 32 24 30 16 12\n");
  EXPECT_HAS(load_error(d.path), "is not a finite number");
  d.write("cameras.txt", "3 PINHOLE 10 10 1 2 3 4\n");
  EXPECT_HAS(load_error(d.path), "uses camera 7, which");
  good();

  d.write("images.txt", "5 1 0 0 0 0 0 0 3 a.png\n6 1 0 0 0 0 0 0 7 b.png\n");
  EXPECT_HAS(load_error(d.path), "images.txt: line 2: expected the POINTS2D line (X Y POINT3D_ID triples) of image 5 'a.png'");
  d.write("images.txt", "5 2 0 0 0 0 0 0 3 a.png\n\n");
  EXPECT_HAS(load_error(d.path), "line 1 (image 5 'a.png'): quaternion (QW QX QY QZ) has norm 2");
  d.write("images.txt", "5 1 0 0 0 0 0 3 a.png\n\n");
  EXPECT_HAS(load_error(d.path), "images.txt: line 1: expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
  d.write("images.txt", "5 1 0 0 0 0 0 0 3 a.png\n\n5 1 0 0 0 0 0 0 3 b.png\n\n");
  EXPECT_HAS(load_error(d.path), "image id 5 appears twice");
  fs::remove(d.path / "images.txt");
  EXPECT_HAS(load_error(d.path), "images.bin: file not found (nor images.txt)");
  good();

  // Binary: truncated files and trailing bytes.
  write_colmap_model(d.path, sample_model(), true);
  EXPECT_EQ(load_error(d.path), "");
  fs::resize_file(d.path / "images.bin", fs::file_size(d.path / "images.bin") - 5);
  EXPECT_HAS(load_error(d.path), "images.bin: truncated");
  write_colmap_model(d.path, sample_model(), true);
  std::ofstream(d.path / "cameras.bin", std::ios::app | std::ios::binary) << "xx";
  EXPECT_HAS(load_error(d.path), "cameras.bin: 2 bytes after the last camera");
  write_colmap_model(d.path, sample_model(), true);
  {
    std::fstream f(d.path / "cameras.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(8 + 4);
    int32_t bad = 42;
    f.write(reinterpret_cast<const char*>(&bad), 4);
  }
  EXPECT_HAS(load_error(d.path), "camera entry 0 (camera 3): unknown camera model id 42");
}

TEST(ColmapModel, FindsTheModelUnderSparse0ThenSparse) {
  TempDir d("find");
  EXPECT_TRUE(find_colmap_model_dir(d.path).empty());
  write_colmap_model(d.path / "sparse", sample_model(), true);
  EXPECT_EQ(find_colmap_model_dir(d.path), d.path / "sparse");
  write_colmap_model(d.path / "sparse" / "0", sample_model(), false);
  EXPECT_EQ(find_colmap_model_dir(d.path), d.path / "sparse" / "0");
}

TEST(ColmapModel, ModelNamesAndParameterCountsAreColmaps) {
  EXPECT_EQ(colmap_model_from_name("RADIAL"), ColmapModelId::Radial);
  EXPECT_EQ(colmap_model_from_id(4), ColmapModelId::OpenCV);
  EXPECT_FALSE(colmap_model_from_id(11).has_value());
  EXPECT_EQ(colmap_model_param_count(ColmapModelId::OpenCV), 8u);
  EXPECT_EQ(colmap_model_param_count(ColmapModelId::SimpleRadial), 4u);
  EXPECT_STREQ(colmap_model_name(ColmapModelId::ThinPrismFisheye), "THIN_PRISM_FISHEYE");
}
