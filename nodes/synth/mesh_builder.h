// Builds a Mesh out of boxes, cylinders and spheres, one object id per begin_object() call.
// Faces wind counter-clockwise seen from outside (outward normals). Faces that would lie
// flush against another surface (a box's bottom on the floor, a picture's back on a wall) can
// be left out with a face mask, which avoids coplanar z-fighting in every renderer.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"

namespace iif::synth {

// Faces of an axis-aligned box.
enum BoxFace : uint32_t {
  kXNeg = 1, kXPos = 2, kYNeg = 4, kYPos = 8, kZNeg = 16, kZPos = 32,
  kAllFaces = 63,
  kNoBottom = kAllFaces & ~kZNeg,
  kNoTop = kAllFaces & ~kZPos,
};

class MeshBuilder {
 public:
  int32_t begin_object(std::string name);  // returns the new object id
  int32_t current_object() const { return int32_t(mesh_.object_names.size()) - 1; }

  // Each returns the indices of the triangles it added.
  std::vector<uint32_t> add_quad(const Vec3f& a, const Vec3f& b, const Vec3f& c, const Vec3f& d);
  std::vector<uint32_t> add_box(const Vec3f& lo, const Vec3f& hi, uint32_t faces = kAllFaces);
  // Only the listed face of a box (for emitting faces that must be known by triangle index).
  std::vector<uint32_t> add_box_face(const Vec3f& lo, const Vec3f& hi, BoxFace face);
  // Vertical cylinder standing on `base` (z up), `segments` sides; caps optional.
  std::vector<uint32_t> add_cylinder(const Vec3f& base, float radius, float height, int segments,
                                     bool bottom_cap = true, bool top_cap = true);
  std::vector<uint32_t> add_sphere(const Vec3f& centre, float radius, int rings, int segments);

  const Mesh& mesh() const { return mesh_; }
  Mesh take() { return std::move(mesh_); }

 private:
  uint32_t vertex(const Vec3f& p);
  uint32_t triangle(uint32_t a, uint32_t b, uint32_t c);
  Mesh mesh_;
};

}  // namespace iif::synth
