#include "synth/mesh_builder.h"

#include <cmath>
#include <stdexcept>

namespace iif::synth {

int32_t MeshBuilder::begin_object(std::string name) {
  mesh_.object_names.push_back(std::move(name));
  return current_object();
}

uint32_t MeshBuilder::vertex(const Vec3f& p) {
  mesh_.positions.push_back(p);
  return uint32_t(mesh_.positions.size() - 1);
}

uint32_t MeshBuilder::triangle(uint32_t a, uint32_t b, uint32_t c) {
  if (mesh_.object_names.empty()) throw std::logic_error("MeshBuilder: begin_object() before adding geometry");
  mesh_.triangles.push_back({a, b, c});
  mesh_.object_id.push_back(current_object());
  return uint32_t(mesh_.triangles.size() - 1);
}

std::vector<uint32_t> MeshBuilder::add_quad(const Vec3f& a, const Vec3f& b, const Vec3f& c, const Vec3f& d) {
  uint32_t ia = vertex(a), ib = vertex(b), ic = vertex(c), id = vertex(d);
  return {triangle(ia, ib, ic), triangle(ia, ic, id)};
}

std::vector<uint32_t> MeshBuilder::add_box_face(const Vec3f& lo, const Vec3f& hi, BoxFace face) {
  const float x0 = lo.x, y0 = lo.y, z0 = lo.z, x1 = hi.x, y1 = hi.y, z1 = hi.z;
  switch (face) {
    case kXNeg: return add_quad({x0, y0, z0}, {x0, y0, z1}, {x0, y1, z1}, {x0, y1, z0});
    case kXPos: return add_quad({x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1}, {x1, y0, z1});
    case kYNeg: return add_quad({x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1});
    case kYPos: return add_quad({x0, y1, z0}, {x0, y1, z1}, {x1, y1, z1}, {x1, y1, z0});
    case kZNeg: return add_quad({x0, y0, z0}, {x0, y1, z0}, {x1, y1, z0}, {x1, y0, z0});
    case kZPos: return add_quad({x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1});
    default: throw std::logic_error("add_box_face: one face expected");
  }
}

std::vector<uint32_t> MeshBuilder::add_box(const Vec3f& lo, const Vec3f& hi, uint32_t faces) {
  std::vector<uint32_t> tris;
  for (BoxFace f : {kXNeg, kXPos, kYNeg, kYPos, kZNeg, kZPos})
    if (faces & f) {
      auto t = add_box_face(lo, hi, f);
      tris.insert(tris.end(), t.begin(), t.end());
    }
  return tris;
}

std::vector<uint32_t> MeshBuilder::add_cylinder(const Vec3f& base, float radius, float height, int segments,
                                                bool bottom_cap, bool top_cap) {
  std::vector<uint32_t> tris;
  std::vector<uint32_t> lo, hi;
  for (int i = 0; i < segments; ++i) {
    float phi = 2 * kPi * float(i) / float(segments);
    Vec3f off{radius * std::cos(phi), radius * std::sin(phi), 0};
    lo.push_back(vertex(base + off));
    hi.push_back(vertex(base + off + Vec3f(0, 0, height)));
  }
  for (int i = 0; i < segments; ++i) {
    int j = (i + 1) % segments;
    tris.push_back(triangle(lo[i], lo[j], hi[j]));
    tris.push_back(triangle(lo[i], hi[j], hi[i]));
  }
  if (bottom_cap) {
    uint32_t c = vertex(base);
    for (int i = 0; i < segments; ++i) tris.push_back(triangle(c, lo[(i + 1) % segments], lo[i]));
  }
  if (top_cap) {
    uint32_t c = vertex(base + Vec3f(0, 0, height));
    for (int i = 0; i < segments; ++i) tris.push_back(triangle(c, hi[i], hi[(i + 1) % segments]));
  }
  return tris;
}

std::vector<uint32_t> MeshBuilder::add_sphere(const Vec3f& centre, float radius, int rings, int segments) {
  std::vector<uint32_t> tris;
  std::vector<std::vector<uint32_t>> grid(rings + 1);
  for (int r = 0; r <= rings; ++r) {
    float theta = kPi * float(r) / float(rings);
    for (int s = 0; s < segments; ++s) {
      float phi = 2 * kPi * float(s) / float(segments);
      Vec3f d{std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
      grid[r].push_back(vertex(centre + d * radius));
      if (r == 0 || r == rings) break;  // one pole vertex
    }
  }
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      int t = (s + 1) % segments;
      auto at = [&](int ring, int seg) { return grid[ring].size() == 1 ? grid[ring][0] : grid[ring][seg]; };
      if (r > 0) tris.push_back(triangle(at(r, s), at(r + 1, s), at(r, t)));
      if (r + 1 < rings) tris.push_back(triangle(at(r, t), at(r + 1, s), at(r + 1, t)));
    }
  return tris;
}

}  // namespace iif::synth
