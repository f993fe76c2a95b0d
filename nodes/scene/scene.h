// The Scene: mesh with per-triangle object ids, posed cameras, input images, exposures and
// optional ground truth. Loaders (FIPT/IRIS/IIF layout, nerfstudio/ScanNet++) produce it;
// every stage reads it.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/math.h"
#include "iif/value.h"

namespace iif {

struct Ray {
  Vec3f origin, dir;  // dir unit length
};

// Pinhole camera in the OpenCV convention internally (x right, y down, z forward);
// loaders convert their file's convention into this one (docs/method.md §1.3).
struct Camera {
  int width = 0, height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  Mat4 c2w;  // camera-to-world, rigid

  // Ray through image position (u, v) in pixels; pixel (x, y) has its centre at (x+0.5, y+0.5).
  Ray ray(float u, float v) const {
    Vec3f d_cam{(u - cx) / fx, (v - cy) / fy, 1.0f};
    return {c2w.translation(), normalize(c2w.transform_vector(d_cam))};
  }
  // World point to pixel coordinates; returns false when behind the camera.
  bool project(const Vec3f& p, Vec2f& uv) const {
    Vec3f q = c2w.rigid_inverse().transform_point(p);
    if (q.z <= 1e-8f) return false;
    uv = {fx * q.x / q.z + cx, fy * q.y / q.z + cy};
    return true;
  }
};

struct Mesh {
  std::vector<Vec3f> positions;
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<int32_t> object_id;  // per triangle, in [0, object_names.size())
  std::vector<std::string> object_names;
  size_t num_objects() const { return object_names.size(); }
};

// Area of triangle t of m (half the cross product of its edges from vertex 0).
inline float triangle_area(const Mesh& m, size_t t) {
  const auto& tri = m.triangles[t];
  const Vec3f& p0 = m.positions[tri[0]];
  return 0.5f * length(cross(m.positions[tri[1]] - p0, m.positions[tri[2]] - p0));
}

// The point of triangle t of m at (u1, u2) in [0, 1)^2, uniform in area (square-root
// parametrisation): what every sampler of mesh surfaces draws with.
inline Vec3f triangle_point(const Mesh& m, size_t t, float u1, float u2) {
  const auto& tri = m.triangles[t];
  const float su = std::sqrt(u1);
  return m.positions[tri[0]] * (1 - su) + m.positions[tri[1]] * (su * (1 - u2)) + m.positions[tri[2]] * (su * u2);
}

// Ground truth of one view (empty images when absent).
struct ViewTruth {
  Image albedo, roughness, metallic, emission;  // linear; roughness/metallic 1 channel
};

struct View {
  std::string name;  // e.g. "000_0001"
  Camera camera;
  Image image;          // RGB; linear HDR, or LDR bytes / 255 (camera response unknown)
  float exposure = 1;   // multiplies radiance before the camera response (LDR)
  std::vector<int32_t> object_index;  // per pixel object id (-1: background); empty = derive by ray casting
  ViewTruth truth;
};

// Camera response, 3 x N samples of a monotone curve on [0, 1] (docs/method.md §1.3, §9.1:
// crf.npy is 3 x 1024).
struct CrfTable {
  std::vector<float> curve[3];
  bool empty() const { return curve[0].empty(); }
};

class Scene final : public TypedValue<Scene> {
 public:
  static constexpr const char* kTypeName = "Scene";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "mesh with object ids, posed views, images, exposures, optional ground truth";

  std::filesystem::path root;  // folder it was loaded from (informational; not hashed)
  Mesh mesh;
  std::vector<View> views;
  bool ldr = false;           // input images are 8-bit with an unknown camera response
  CrfTable truth_crf;         // ground-truth response when known (evaluation only)
  bool has_truth() const { return !views.empty() && !views[0].truth.albedo.empty(); }

  void serialize(Writer& w) const override;
  static std::shared_ptr<const Scene> deserialize(Reader& r);
};

}  // namespace iif
