// Test helper (header-only): writes a small, valid FIPT/IRIS/IIF scene folder that a test then
// breaks in one specific way. Not part of the library.
#pragma once
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "io/npy.h"
#include "scene/fipt_loader.h"

namespace iif::scene::testing {

struct FiptFixture {
  std::filesystem::path root;
  int width = 8, height = 6, views = 3;
  double focal = 7.0;  // pixels
  bool ldr = false;
  std::vector<Mat4> c2w_file;  // file convention

  explicit FiptFixture(const std::string& tag) {
    root = std::filesystem::temp_directory_path() / ("iif_fipt_" + tag + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(root);
    std::filesystem::create_directories(root / "train" / "Image" / "cam");
  }
  ~FiptFixture() { std::filesystem::remove_all(root); }
  std::filesystem::path train() const { return root / "train"; }
  double camera_angle_x() const { return 2.0 * std::atan(0.5 * width / focal); }

  // Frame i: camera at (i, 0.5, 3) looking toward -z in the file convention (file camera z
  // forward, so the file c2w rotates file +z onto world -z: a 180 degree turn about y).
  static Mat4 default_pose(int i) {
    Mat4 m;
    m(0, 0) = -1; m(0, 2) = 0; m(0, 3) = float(i) * 0.25f;
    m(1, 1) = 1; m(1, 3) = 0.5f;
    m(2, 0) = 0; m(2, 2) = -1; m(2, 3) = 3.0f;
    return m;
  }

  void write_obj(const std::string& text = "") {
    std::ofstream f(root / "scene.obj");
    f << (text.empty() ? "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv -1 -1 1\nv 1 -1 1\n"
                         "o floor\nusemtl grey\nf 1 2 3\nf 1 3 4\no wall\nusemtl red\nf 1 2 6\nf 1 6 5\n"
                       : text);
  }
  void write_transforms(int frames = -1, const std::vector<Mat4>& poses = {}) {
    if (frames < 0) frames = views;
    nlohmann::json j;
    j["camera_angle_x"] = camera_angle_x();
    j["frames"] = nlohmann::json::array();
    c2w_file.clear();
    for (int i = 0; i < frames; ++i) {
      Mat4 m = i < int(poses.size()) ? poses[i] : default_pose(i);
      c2w_file.push_back(m);
      nlohmann::json rows = nlohmann::json::array();
      for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
      j["frames"].push_back({{"file_path", "./train/Image/" + fipt_view_name(i)}, {"transform_matrix", rows}});
    }
    std::ofstream(train() / "transforms.json") << j.dump(2);
  }
  Image view_image(int i, int channels = 3) const {
    Image im(width, height, channels);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        for (int c = 0; c < channels; ++c) im.at(x, y, c) = float((x + 2 * y + 3 * c + i) % 7) / 8.0f;
    return im;
  }
  void write_images(int count = -1) {
    if (count < 0) count = views;
    for (int i = 0; i < count; ++i)
      write_image(train() / "Image" / (fipt_view_name(i) + (ldr ? ".png" : ".exr")), view_image(i));
  }
  void write_exposure(int count = -1) {
    if (count < 0) count = views;
    std::vector<float> e;
    for (int i = 0; i < count; ++i) e.push_back(0.5f + 0.25f * float(i));
    npy::write<float>(train() / "Image" / "cam" / "exposure.npy", {int64_t(count)}, e);
  }
  void write_crf() {
    std::vector<float> crf(3 * 1024);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 1024; ++k) crf[c * 1024 + k] = std::pow(float(k) / 1023.0f, 1.0f / (2.0f + 0.1f * c));
    npy::write<float>(train() / "Image" / "cam" / "crf.npy", {3, 1024}, crf);
  }
  // Object id map: left half object 0 (floor), right half object 1 (wall), top row background.
  Image index_map(float background = -1) const {
    Image im(width, height, 1);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) im.at(x, y) = y == 0 ? background : (x < width / 2 ? 0.0f : 1.0f);
    return im;
  }
  void write_index(int count = -1) {
    if (count < 0) count = views;
    for (int i = 0; i < count; ++i) write_image(train() / "IndexMA" / (fipt_view_name(i) + ".exr"), index_map());
    std::ofstream ids(train() / "IndexMA" / "object_ids.txt");
    for (int i = 0; i < count; ++i) ids << "0 1\n";
  }
  void write_truth() {
    for (int i = 0; i < views; ++i) {
      Image a(width, height, 3, 0.25f), r(width, height, 1, 0.5f), m(width, height, 1, 0.0f), e(width, height, 3, 0.0f);
      a.at(1, 1, 0) = 0.75f;
      write_image(train() / "BaseCol" / (fipt_view_name(i) + ".exr"), a);
      write_image(train() / "Roughness" / (fipt_view_name(i) + ".exr"), r);
      write_image(train() / "Metallic" / (fipt_view_name(i) + ".exr"), m);
      write_image(train() / "Emit" / (fipt_view_name(i) + ".exr"), e);
    }
  }
  void write_all() {
    write_obj();
    write_transforms();
    write_images();
    if (ldr) write_exposure();
    write_crf();
    write_index();
    write_truth();
  }
};

}  // namespace iif::scene::testing
