// Small procedural meshes for the render tests and benchmarks (header-only, no I/O).
#pragma once
#include <string>

#include "core/math.h"
#include "scene/scene.h"

namespace iif::test_meshes {

// Appends a quad p0, p0+e1, p0+e1+e2, p0+e2 (normal e1 x e2) as two triangles; returns the first
// triangle index.
inline uint32_t add_quad(Mesh& m, Vec3f p0, Vec3f e1, Vec3f e2, int32_t object) {
  uint32_t base = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), {p0, p0 + e1, p0 + e1 + e2, p0 + e2});
  uint32_t first = uint32_t(m.triangles.size());
  m.triangles.push_back({base, base + 1, base + 2});
  m.triangles.push_back({base, base + 2, base + 3});
  m.object_id.push_back(object);
  m.object_id.push_back(object);
  while (m.object_names.size() <= size_t(object)) {
    std::string name = "object";  // (not "object" + to_string: GCC 12 -Wrestrict false positive)
    name += std::to_string(m.object_names.size());
    m.object_names.push_back(name);
  }
  return first;
}

// Axis-aligned box [lo, hi] as 6 quads (12 triangles), normals pointing outwards.
inline void add_box(Mesh& m, Vec3f lo, Vec3f hi, int32_t object) {
  Vec3f d = hi - lo;
  Vec3f ex{d.x, 0, 0}, ey{0, d.y, 0}, ez{0, 0, d.z};
  add_quad(m, lo, ey, ex, object);                  // z = lo (normal -z)
  add_quad(m, lo + ez, ex, ey, object);             // z = hi (normal +z)
  add_quad(m, lo, ex, ez, object);                  // y = lo (normal -y)
  add_quad(m, lo + ey, ez, ex, object);             // y = hi (normal +y)
  add_quad(m, lo, ez, ey, object);                  // x = lo (normal -x)
  add_quad(m, lo + ex, ey, ez, object);             // x = hi (normal +x)
}

// A pinhole camera at `eye` looking along +z of the world rotated so that it looks at `target`
// (OpenCV convention: x right, y down, z forward).
inline Camera look_at(Vec3f eye, Vec3f target, Vec3f up, int w, int h, float fov_x_rad) {
  Vec3f z = normalize(target - eye);
  Vec3f x = normalize(cross(z, up));  // right
  Vec3f y = cross(z, x);              // down
  Camera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 0.5f * w / std::tan(0.5f * fov_x_rad);
  c.cx = 0.5f * w;
  c.cy = 0.5f * h;
  for (int r = 0; r < 3; ++r) {
    c.c2w(r, 0) = x[r];
    c.c2w(r, 1) = y[r];
    c.c2w(r, 2) = z[r];
    c.c2w(r, 3) = eye[r];
  }
  return c;
}

// A room-like scene: a closed room with a ceiling light panel, and furniture-like boxes.
// Object 0 is the room, 1 the light panel, 2.. the boxes.
inline Mesh make_room(int boxes = 8) {
  Mesh m;
  Vec3f lo{-3, -1.5f, -4}, hi{3, 1.5f, 4};
  add_box(m, lo, hi, 0);
  add_quad(m, {-0.6f, -1.49f, -0.6f}, {1.2f, 0, 0}, {0, 0, 1.2f}, 1);  // light under the ceiling (y down = up)
  for (int i = 0; i < boxes; ++i) {
    float fx = -2.4f + 4.8f * float((i * 37) % 11) / 10.0f;
    float fz = -3.2f + 6.4f * float((i * 53) % 13) / 12.0f;
    float s = 0.3f + 0.1f * float(i % 4);
    float hgt = 0.4f + 0.25f * float(i % 5);
    add_box(m, {fx - s, 1.5f - hgt, fz - s}, {fx + s, 1.5f, fz + s}, 2 + i);
  }
  return m;
}

}  // namespace iif::test_meshes
