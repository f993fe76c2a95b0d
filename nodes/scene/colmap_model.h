// A COLMAP sparse model (cameras, images, points3D) as COLMAP itself writes it, in its text
// (`cameras.txt`, `images.txt`, `points3D.txt`) or binary (`.bin`) form
// (https://colmap.github.io/format.html). Read strictly: every problem is a LoadError naming
// the file and the entry (camera / image id, line). A writer of the same files exists for the
// tests and for exporting a scene with known poses (colmap_export.h).
//
// Conventions kept as COLMAP has them: an image's (qvec, tvec) is the world-to-camera
// transform, X_cam = R(q) X_world + t, q = (qw, qx, qy, qz); the camera looks along +z with x
// right and y down (the OpenCV camera, which is ours); pixel centres are at +0.5 (also ours).
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/math.h"
#include "scene/load_common.h"

namespace iif::scene {

// COLMAP's camera models in the order of their binary model ids (COLMAP 3.8).
enum class ColmapModelId : int32_t {
  SimplePinhole = 0, Pinhole = 1, SimpleRadial = 2, Radial = 3, OpenCV = 4, OpenCVFisheye = 5,
  FullOpenCV = 6, Fov = 7, SimpleRadialFisheye = 8, RadialFisheye = 9, ThinPrismFisheye = 10,
};
// Name ("PINHOLE") and parameter count of a model id; nullopt for an id COLMAP does not define.
std::optional<ColmapModelId> colmap_model_from_name(const std::string& name);
std::optional<ColmapModelId> colmap_model_from_id(int32_t id);
const char* colmap_model_name(ColmapModelId m);
size_t colmap_model_param_count(ColmapModelId m);

struct ColmapCamera {
  uint32_t id = 0;
  ColmapModelId model = ColmapModelId::Pinhole;
  uint64_t width = 0, height = 0;
  std::vector<double> params;  // in COLMAP's order for the model (f or fx, fy, cx, cy, k...)
};

struct ColmapImage {
  uint32_t id = 0;
  std::array<double, 4> qvec{1, 0, 0, 0};  // qw, qx, qy, qz: world-to-camera rotation
  std::array<double, 3> tvec{0, 0, 0};     // world-to-camera translation
  uint32_t camera_id = 0;
  std::string name;  // relative to the image folder, as given to COLMAP
};

// points3D are read for their count and positions only (the loader checks that they lie near
// the mesh, which catches a model not aligned to the mesh's frame); tracks and colours are
// read past, nothing downstream uses them.
struct ColmapModel {
  std::vector<ColmapCamera> cameras;  // in file order
  std::vector<ColmapImage> images;    // in file order
  std::vector<Vec3f> points;
  std::filesystem::path cameras_file, images_file, points_file;  // what was read (empty: not read)
  const ColmapCamera* camera(uint32_t id) const;
};

// The folder holding the model under a scene root: sparse/0/ when it has a model, else sparse/;
// empty when neither has cameras.txt or cameras.bin.
std::filesystem::path find_colmap_model_dir(const std::filesystem::path& root);
// Reads <dir>/{cameras,images,points3D}.bin, or .txt where the .bin is absent (each file on
// its own; points3D may be missing, with a warning). Files read go into the report.
ColmapModel read_colmap_model(const std::filesystem::path& dir, LoadReport& report);

// Writes the model (points3D with empty tracks). `binary` picks .bin or .txt.
void write_colmap_model(const std::filesystem::path& dir, const ColmapModel& model, bool binary);

// World-to-camera (q, t) <-> camera-to-world matrix (q need not be normalised; it is).
Mat4 colmap_cam_to_world(const std::array<double, 4>& qvec, const std::array<double, 3>& tvec);
void colmap_world_to_cam(const Mat4& c2w, std::array<double, 4>& qvec, std::array<double, 3>& tvec);

}  // namespace iif::scene
