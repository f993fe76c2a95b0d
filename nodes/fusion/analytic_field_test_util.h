// Test helpers: a tiny mesh and a MaterialField given by closed-form functions of position and
// object, so that baked textures and summaries can be checked against exact values.
#pragma once
#include <cmath>
#include <memory>
#include <stdexcept>

#include "fusion/material_field.h"
#include "render/test_meshes.h"
#include "scene/scene.h"

namespace iif::testing_util {

// albedo = (x, y, 0.5) clamped; roughness = 0.2 + 0.3 * object; metallic = object == 1.
class AnalyticField final : public MaterialField {
 public:
  static MaterialSample eval(const Vec3f& p, int32_t object) {
    MaterialSample s;
    s.albedo = {clamp01(p.x), clamp01(p.y), 0.5f};
    s.roughness = 0.2f + 0.3f * float(std::max(object, 0));
    s.metallic = object == 1 ? 1.0f : 0.0f;
    return s;
  }
  void query(int, const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* out) const override {
    for (size_t i = 0; i < n; ++i) out[i] = eval(points[i], objects ? objects[i] : -1);
  }
  std::string kind() const override { return "test_analytic"; }
  void serialize(Writer& w) const override { w.str(kind()); }
};

// Two unit squares in the z = 0 plane, [0,1]^2 (object 0, "floor") and [1,2] x [0,1] (object 1,
// "plate"), two triangles each.
inline Mesh two_squares() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {2, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 2}};
  m.object_id = {0, 0, 1, 1};
  m.object_names = {"floor", "plate"};
  return m;
}

// A field that varies within every pixel of plane_scene(), so maps from different sub-pixel
// samples differ everywhere.
class StripesField final : public MaterialField {
 public:
  void query(int, const Vec3f* p, const int32_t*, size_t n, MaterialSample* out) const override {
    for (size_t i = 0; i < n; ++i) {
      const float s = 0.5f + 0.4f * std::sin(9.0f * p[i].x) * std::cos(7.0f * p[i].y);
      out[i] = MaterialSample{};
      out[i].albedo = Vec3f(s, 1.0f - s, 0.5f * s);
      out[i].roughness = 0.3f + 0.5f * s;
      out[i].metallic = s * s;
    }
  }
  std::string kind() const override { return "test_stripes"; }
  void serialize(Writer& w) const override { w.str(kind()); }
};

// A 12 x 8 view "000_0001" looking down +z at the plane z = 3 (pixel column u = 6 + 2 X): object
// 0 ("a") for X in [-4, seam), object 1 ("b") for [seam, right); beyond `right` the rays miss.
inline std::shared_ptr<Scene> plane_scene(float seam = 0.0f, float right = 4.0f) {
  auto scene = std::make_shared<Scene>();
  View v;
  v.name = "000_0001";
  v.camera.width = 12, v.camera.height = 8, v.camera.fx = v.camera.fy = 6, v.camera.cx = 6, v.camera.cy = 4;
  scene->views.push_back(v);
  scene->mesh.object_names = {"a", "b"};
  test_meshes::add_quad(scene->mesh, {-4, -2, 3}, {seam + 4, 0, 0}, {0, 4, 0}, 0);
  test_meshes::add_quad(scene->mesh, {seam, -2, 3}, {right - seam, 0, 0}, {0, 4, 0}, 1);
  return scene;
}

}  // namespace iif::testing_util
