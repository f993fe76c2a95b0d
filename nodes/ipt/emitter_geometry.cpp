#include "ipt/emitter_geometry.h"

#include <algorithm>
#include <stdexcept>

namespace iif::ipt {

Vec3f triangle_normal(const Mesh& mesh, uint32_t tri) {
  const auto& t = mesh.triangles[tri];
  const Vec3f &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
  return normalize(cross(b - a, c - a));
}

EmitterGeometry::EmitterGeometry(const Mesh& mesh, const std::vector<uint32_t>& triangles,
                                 const std::vector<float>& weights)
    : mesh_(&mesh), tris_(triangles) {
  if (!weights.empty() && weights.size() != triangles.size())
    throw std::invalid_argument("EmitterGeometry: one weight per triangle expected");
  of_prim_.assign(mesh.triangles.size(), -1);
  double total = 0;
  for (size_t e = 0; e < tris_.size(); ++e) {
    if (tris_[e] >= mesh.triangles.size()) throw std::invalid_argument("EmitterGeometry: triangle index out of range");
    of_prim_[tris_[e]] = int32_t(e);
    area_.push_back(triangle_area(mesh, tris_[e]));
    double w = area_.back() * (weights.empty() ? 1.0f : std::max(weights[e], 0.0f));
    total += w;
    cdf_.push_back(float(total));
    select_.push_back(float(w));
  }
  for (size_t e = 0; e < tris_.size(); ++e) {
    cdf_[e] = total > 0 ? float(cdf_[e] / total) : float(e + 1) / float(tris_.size());
    select_[e] = total > 0 ? float(select_[e] / total) : 1.0f / float(tris_.size());
  }
}

float EmitterGeometry::pdf_solid_angle(int e, const Vec3f& x, const Vec3f& y, const Vec3f& ny) const {
  Vec3f d = y - x;
  float d2 = dot(d, d);
  float cos_l = std::abs(dot(ny, d)) / std::sqrt(std::max(d2, 1e-20f));
  if (cos_l <= 1e-6f || area_[size_t(e)] <= 0) return 0;
  return select_[size_t(e)] / area_[size_t(e)] * d2 / cos_l;
}

Vec3f EmitterGeometry::point(int e, float u1, float u2) const { return triangle_point(*mesh_, tris_[size_t(e)], u1, u2); }

LightSample EmitterGeometry::sample(float u_select, float u1, float u2) const {
  LightSample s;
  if (tris_.empty()) return s;
  int e = int(std::lower_bound(cdf_.begin(), cdf_.end(), u_select) - cdf_.begin());
  e = std::min(e, int(tris_.size()) - 1);
  while (e > 0 && select_[size_t(e)] <= 0) --e;  // never land on a zero-weight triangle
  s.emitter = e;
  s.point = point(e, u1, u2);
  s.normal = triangle_normal(*mesh_, tris_[size_t(e)]);
  s.pdf_area = area_[size_t(e)] > 0 ? select_[size_t(e)] / area_[size_t(e)] : 0;
  return s;
}

}  // namespace iif::ipt
