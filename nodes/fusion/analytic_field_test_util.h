// Test helpers: a tiny mesh and a MaterialField given by closed-form functions of position and
// object, so that baked textures and summaries can be checked against exact values.
#pragma once
#include <stdexcept>

#include "fusion/material_field.h"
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

}  // namespace iif::testing_util
