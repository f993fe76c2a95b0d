// Test helper (header-only): writes a small, valid COLMAP folder (sparse model, images, mesh)
// that a test then changes in one specific way. Not part of the library.
#pragma once
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/image_io.h"
#include "io/ply.h"
#include "scene/colmap_model.h"

namespace iif::scene::testing {

struct ColmapFixture {
  std::filesystem::path root;
  ColmapModel model;
  int width = 16, height = 10;

  // Three cameras at (i - 1, 0, -4) looking along world +z (COLMAP identity rotation: the camera
  // axes are the world axes), toward a mesh in the plane z = 0.
  explicit ColmapFixture(const std::string& tag) {
    root = std::filesystem::temp_directory_path() / ("iif_colmap_" + tag + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(root);
    std::filesystem::create_directories(root / "images");
    model.cameras.push_back({1, ColmapModelId::Pinhole, uint64_t(width), uint64_t(height), {20.0, 22.0, 7.5, 5.0}});
    for (uint32_t i = 0; i < 3; ++i) {
      ColmapImage im;
      im.id = 10 + i;  // ids unrelated to the name order, as COLMAP's often are
      im.camera_id = 1;
      // t = -R c with R = I, c = (i - 1, 0, -4).
      im.tvec = {-(double(i) - 1.0), 0.0, 4.0};
      im.name = "view_" + std::to_string(2 - i) + ".png";
      model.images.push_back(im);
    }
    model.points = {{0, 0, 0}, {0.5f, 0.5f, 0}, {-0.5f, 0.2f, 0}};
  }
  ~ColmapFixture() { std::filesystem::remove_all(root); }
  std::filesystem::path sparse() const { return root / "sparse" / "0"; }

  void write_model(bool binary = false, const std::filesystem::path& dir = {}) {
    write_colmap_model(dir.empty() ? sparse() : dir, model, binary);
  }
  void write_images(const std::string& ext = ".png") {
    for (const auto& im : model.images) {
      const ColmapCamera* c = model.camera(im.camera_id);
      std::filesystem::path p = root / "images" / im.name;
      p.replace_extension(ext);
      write_image(p, Image(int(c->width), int(c->height), 3, 0.5f));
    }
  }
  // Two unit quads in z = 0, apart: x in [-2, -1] and [1, 2]; optional per-face labels.
  void write_ply(bool labels, const std::string& name = "mesh.ply") {
    std::vector<std::array<float, 3>> pos{{-2, -1, 0}, {-1, -1, 0}, {-1, 1, 0}, {-2, 1, 0},
                                          {1, -1, 0},  {2, -1, 0},  {2, 1, 0},  {1, 1, 0}};
    std::vector<std::array<uint32_t, 3>> tri{{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}};
    std::map<std::string, std::vector<int32_t>> props;
    if (labels) props["label"] = {3, 3, 1, 1};
    ply::write(root / name, ply::Format::Ascii, pos, tri, props);
  }
  void write_all() {
    write_model();
    write_images();
    write_ply(true);
  }
};

}  // namespace iif::scene::testing
