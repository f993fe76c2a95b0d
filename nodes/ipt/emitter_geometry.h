// Emitting triangles as the light-transport code needs them: per-primitive lookup, areas, and
// sampling of a point on an emitter (triangle chosen with probability proportional to a weight:
// area for the lighting solve, where the power is still unknown; power x area elsewhere).
#pragma once
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"

namespace iif::ipt {

struct LightSample {
  int emitter = -1;
  Vec3f point, normal;
  float pdf_area = 0;  // probability per unit area (selection x 1 / area)
};

class EmitterGeometry {
 public:
  EmitterGeometry() = default;
  // weights: empty = area; otherwise one per triangle, multiplied by its area.
  EmitterGeometry(const Mesh& mesh, const std::vector<uint32_t>& triangles, const std::vector<float>& weights = {});

  size_t size() const { return tris_.size(); }
  bool empty() const { return tris_.empty(); }
  int of_prim(uint32_t prim) const { return prim < of_prim_.size() ? of_prim_[prim] : -1; }
  uint32_t triangle(int e) const { return tris_[size_t(e)]; }
  float area(int e) const { return area_[size_t(e)]; }
  // Solid-angle pdf of having sampled point y on emitter e seen from x.
  float pdf_solid_angle(int e, const Vec3f& x, const Vec3f& y, const Vec3f& ny) const;
  LightSample sample(float u_select, float u1, float u2) const;
  // The point of emitter e at (u1, u2) in [0, 1)^2, uniform in area (square-root parametrisation).
  Vec3f point(int e, float u1, float u2) const;

 private:
  const Mesh* mesh_ = nullptr;
  std::vector<uint32_t> tris_;
  std::vector<float> area_, cdf_, select_;  // select_ = selection probability
  std::vector<int32_t> of_prim_;
};

Vec3f triangle_normal(const Mesh& mesh, uint32_t tri);  // unit

}  // namespace iif::ipt
