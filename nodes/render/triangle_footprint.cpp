#include "render/triangle_footprint.h"

#include <algorithm>
#include <cmath>

namespace iif {
namespace {

constexpr double kPad = 1.0;  // pixels of rounding margin around each pixel square

// A convex polygon in pixel coordinates: the projection of a triangle's part in front of the
// camera (3 vertices, or 4 where the camera plane cuts it).
struct Polygon {
  double u[4], v[4];
  int n = 0;
};

// Marks the pixels whose grown square [x - pad, x + 1 + pad] x [y - pad, y + 1 + pad] meets the
// polygon. Separating axes: the bounding box, then each edge's half-plane a u + b v + c >= 0, which
// meets the square iff it holds at the square's corner furthest along (a, b).
void mark_polygon(const Polygon& p, PixelMask& mask) {
  double umin = INFINITY, umax = -INFINITY, vmin = INFINITY, vmax = -INFINITY, area2 = 0;
  for (int i = 0; i < p.n; ++i) {
    const int j = (i + 1) % p.n;
    umin = std::min(umin, p.u[i]);
    umax = std::max(umax, p.u[i]);
    vmin = std::min(vmin, p.v[i]);
    vmax = std::max(vmax, p.v[i]);
    area2 += p.u[i] * p.v[j] - p.u[j] * p.v[i];
  }
  // Clamped in double first: a vertex just in front of the camera plane projects far outside.
  const int W = mask.width, H = mask.height;
  const int xa = int(std::clamp(std::floor(umin - kPad), 0.0, double(W)));
  const int xb = int(std::clamp(std::floor(umax + kPad) + 1.0, 0.0, double(W)));
  const int ya = int(std::clamp(std::floor(vmin - kPad), 0.0, double(H)));
  const int yb = int(std::clamp(std::floor(vmax + kPad) + 1.0, 0.0, double(H)));
  const int edges = std::abs(area2) > 0 ? p.n : 0;  // a line or a point: its bounding box only
  const double orient = area2 < 0 ? -1.0 : 1.0;
  double a[4], b[4], c[4];
  for (int i = 0; i < p.n; ++i) {
    const int j = (i + 1) % p.n;
    a[i] = -orient * (p.v[j] - p.v[i]);  // inward normal of edge i -> j
    b[i] = orient * (p.u[j] - p.u[i]);
    c[i] = -(a[i] * p.u[i] + b[i] * p.v[i]);
  }
  for (int y = ya; y < yb; ++y) {
    uint8_t* row = &mask.on[size_t(y) * size_t(W)];
    for (int x = xa; x < xb; ++x) {
      bool meets = true;
      for (int e = 0; e < edges && meets; ++e) {
        const double cu = a[e] > 0 ? x + 1 + kPad : x - kPad, cv = b[e] > 0 ? y + 1 + kPad : y - kPad;
        meets = a[e] * cu + b[e] * cv + c[e] >= 0;
      }
      row[x] |= uint8_t(meets);
    }
  }
}

}  // namespace

PixelMask triangle_footprint(const Mesh& mesh, const Camera& camera, const std::vector<uint32_t>& triangles) {
  PixelMask mask(std::max(camera.width, 0), std::max(camera.height, 0));
  const Mat4 w2c = camera.c2w.rigid_inverse();
  const Vec3f eye = camera.c2w.translation();
  const float eye_extent = std::max({std::abs(eye.x), std::abs(eye.y), std::abs(eye.z)});
  // A point at 0 < z < near projects into the image only within near * (image half-size / focal
  // length) of the eye's axis, which near * reach bounds with margin (see the clip below).
  const double fmin = std::max(1e-12, double(std::min(std::abs(camera.fx), std::abs(camera.fy))));
  const double reach = 2.0 + 2.0 * (std::max(camera.width, camera.height) + 2 * kPad) / fmin;
  auto every_pixel = [&] {  // the result, once one triangle gives no bound
    std::fill(mask.on.begin(), mask.on.end(), uint8_t(1));
    return std::move(mask);
  };
  for (uint32_t t : triangles) {
    if (t >= mesh.triangles.size()) continue;
    Vec3f q[3];  // camera space
    float zmin = INFINITY, zmax = -INFINITY, extent = 0;
    for (int k = 0; k < 3; ++k) {
      const Vec3f& p = mesh.positions[mesh.triangles[t][size_t(k)]];
      q[k] = w2c.transform_point(p);
      zmin = std::min(zmin, q[k].z);
      zmax = std::max(zmax, q[k].z);
      extent = std::max({extent, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    }
    // Camera rays leave the eye with a positive z, so they meet only points at z > 0, up to the
    // rounding of the eye and of the float transform (relative 1e-5: far above float's).
    const float near = 1e-5f * (1.0f + extent + eye_extent);
    if (!(zmax >= -near)) continue;            // wholly behind (or NaN, which no ray hits)
    if (!(zmax > near)) return every_pixel();  // within rounding of the camera plane: no bound
    if (zmin <= near) {
      // The camera plane cuts it: only the part at z >= near is projected. The cut-off part at
      // 0 < z < near lands inside the image only if it passes within near * reach of the eye, which
      // a triangle whose plane keeps that far from the eye cannot; otherwise every pixel.
      const Vec3f n = cross(q[1] - q[0], q[2] - q[0]);
      const float nn = length(n);
      const float plane_distance = nn > 0 ? std::abs(dot(n, q[0])) / nn : 0.0f;
      if (!(double(plane_distance) > near * reach)) return every_pixel();
    }
    // The polygon at z >= near (Sutherland-Hodgman against one plane), projected: in front of the
    // camera the projection is projective, so the image of a convex polygon is the convex polygon
    // of its projected vertices.
    Polygon poly;
    auto add = [&](const Vec3f& c) {
      poly.u[poly.n] = double(camera.fx) * c.x / c.z + camera.cx;
      poly.v[poly.n] = double(camera.fy) * c.y / c.z + camera.cy;
      ++poly.n;
    };
    for (int i = 0; i < 3; ++i) {
      const Vec3f& a = q[i];
      const Vec3f& b = q[(i + 1) % 3];
      const bool a_in = a.z >= near, b_in = b.z >= near;
      if (a_in) add(a);
      if (a_in != b_in) {
        Vec3f c = a + (b - a) * ((near - a.z) / (b.z - a.z));
        c.z = near;
        add(c);
      }
    }
    mark_polygon(poly, mask);
  }
  return mask;
}

}  // namespace iif
