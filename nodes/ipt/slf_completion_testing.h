// Two parallel plates for the SLF completion tests (slf_completion_test, complete_slf_node_test):
// a floor quad (object 0) at y = 0 under an emitter quad (object 1) at y = 1, both [-2, 2]^2 in x
// and z, with one observed SLF reading in a floor corner, so that every other floor voxel is
// unseen; the analytic radiance of the floor is kd x Le x the panel's view factor.
#pragma once
#include <cmath>
#include <memory>

#include "ipt/constant_field_testing.h"
#include "ipt/surface_light_field.h"
#include "ipt/values.h"

namespace iif::ipt::test_support {

// A floor quad (object 0) at y = 0 under a parallel emitter quad (object 1) at y = 1, both
// [-2, 2]^2 in x and z. `floor_faces_down` flips the floor's winding: completion must then take
// the triangles' other side.
inline Mesh two_plates(bool floor_faces_down) {
  Mesh m;
  m.object_names = {"floor", "panel"};
  const float s = 2;
  m.positions = {{-s, 0, -s}, {s, 0, -s}, {s, 0, s}, {-s, 0, s}, {-s, 1, -s}, {s, 1, -s}, {s, 1, s}, {-s, 1, s}};
  if (floor_faces_down) m.triangles = {{0, 1, 2}, {0, 2, 3}};
  else m.triangles = {{0, 2, 1}, {0, 3, 2}};
  m.triangles.push_back({4, 5, 6});
  m.triangles.push_back({4, 6, 7});
  m.object_id = {0, 0, 1, 1};
  return m;
}

// View factor from a point to the part of a parallel rectangle at height 1 whose corner is
// straight above it, extent x by y (odd in each argument, so signed corners superpose).
inline double corner_factor(double x, double y) {
  const double ax = std::sqrt(1 + x * x), ay = std::sqrt(1 + y * y);
  return (x / ax * std::atan(y / ax) + y / ay * std::atan(x / ay)) / (2 * M_PI);
}
// Point (px, 0, pz) under the panel [-2, 2]^2 at height 1.
inline double panel_factor(double px, double pz) {
  return corner_factor(2 - px, 2 - pz) - corner_factor(-2 - px, 2 - pz) - corner_factor(2 - px, -2 - pz) +
         corner_factor(-2 - px, -2 - pz);
}

struct Plates {
  Mesh mesh;
  std::shared_ptr<SurfaceLightField> slf;
  EmitterSet emitters;
  const MaterialSample material = constant_sample(Vec3f(0.6f, 0.4f, 0.2f), 0.8f, 0.0f);
  ConstantField field{material};
  const Vec3f le{2.0f, 3.0f, 4.0f};
  explicit Plates(bool floor_faces_down = false) : mesh(two_plates(floor_faces_down)) {
    // One observed reading in a floor corner; every other floor voxel is unseen.
    slf = SurfaceLightField::from_points({Vec3f(-1.9f, 0.01f, -1.9f)}, {Vec3f(7, 8, 9)}, 32, Vec3f(-3), 6);
    emitters.emitters = Emitters{{2, 3}, {le, le}};
  }
};


}  // namespace iif::ipt::test_support
