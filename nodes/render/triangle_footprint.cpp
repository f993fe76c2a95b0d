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
  const bool degenerate = !(std::abs(area2) > 0);  // a line or a point: its bounding box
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
      for (int e = 0; e < p.n && meets && !degenerate; ++e) {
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
  const double eye_extent = std::max({std::abs(eye.x), std::abs(eye.y), std::abs(eye.z)});
  // A point at 0 < z < near projects into the image only within near * (image half-size / focal
  // length) of the eye's axis, which near * reach bounds with margin (see the clip below).
  const double fmin = std::max(1e-12, double(std::min(std::abs(camera.fx), std::abs(camera.fy))));
  const double reach = 2.0 + 2.0 * (std::max(camera.width, camera.height) + 2 * kPad) / fmin;
  for (uint32_t t : triangles) {
    if (t >= mesh.triangles.size()) continue;
    double q[3][3];
    double zmin = INFINITY, zmax = -INFINITY, extent = 0;
    for (int k = 0; k < 3; ++k) {
      const Vec3f& p = mesh.positions[mesh.triangles[t][size_t(k)]];
      const Vec3f c = w2c.transform_point(p);
      q[k][0] = c.x;
      q[k][1] = c.y;
      q[k][2] = c.z;
      zmin = std::min(zmin, q[k][2]);
      zmax = std::max(zmax, q[k][2]);
      extent = std::max({extent, double(std::abs(p.x)), double(std::abs(p.y)), double(std::abs(p.z))});
    }
    // Camera rays leave the eye with a positive z, so they meet only points at z > 0, up to the
    // rounding of the eye and of the float transform (relative 1e-5: far above float's).
    const double near = 1e-5 * (1.0 + extent + eye_extent);
    if (!(zmax >= -near)) continue;  // wholly behind (or NaN, which no ray hits)
    if (!(zmax > near)) {            // within rounding of the camera plane: no bound
      std::fill(mask.on.begin(), mask.on.end(), uint8_t(1));
      return mask;
    }
    if (zmin <= near) {
      // The camera plane cuts it: only the part at z >= near is projected. The cut-off part at
      // 0 < z < near lands inside the image only if it passes within near * reach of the eye, which
      // a triangle whose plane keeps that far from the eye cannot; otherwise every pixel.
      const double e1[3] = {q[1][0] - q[0][0], q[1][1] - q[0][1], q[1][2] - q[0][2]};
      const double e2[3] = {q[2][0] - q[0][0], q[2][1] - q[0][1], q[2][2] - q[0][2]};
      const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
      const double nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      const double plane_distance = nn > 0 ? std::abs(n[0] * q[0][0] + n[1] * q[0][1] + n[2] * q[0][2]) / nn : 0.0;
      if (!(plane_distance > near * reach)) {
        std::fill(mask.on.begin(), mask.on.end(), uint8_t(1));
        return mask;
      }
    }
    // The polygon at z >= near (Sutherland-Hodgman against one plane), projected: in front of the
    // camera the projection is projective, so the image of a convex polygon is the convex polygon
    // of its projected vertices.
    Polygon poly;
    for (int i = 0; i < 3; ++i) {
      const double* a = q[i];
      const double* b = q[(i + 1) % 3];
      const bool a_in = a[2] >= near, b_in = b[2] >= near;
      auto add = [&](double x, double y, double z) {
        poly.u[poly.n] = double(camera.fx) * x / z + camera.cx;
        poly.v[poly.n] = double(camera.fy) * y / z + camera.cy;
        ++poly.n;
      };
      if (a_in) add(a[0], a[1], a[2]);
      if (a_in != b_in) {
        const double s = (near - a[2]) / (b[2] - a[2]);
        add(a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), near);
      }
    }
    mark_polygon(poly, mask);
  }
  return mask;
}

}  // namespace iif
