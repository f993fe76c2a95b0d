// The diffuse light a surface no view saw sends back (docs/inverse-rendering.md, "Surfaces no view
// saw"): the SLF has no reading there, so the light is estimated from the surface's fused diffuse
// albedo under the frozen field: one next-event sample on the emitters and one cosine-sampled ray,
// power heuristic. Emitter contributions go to a callback (linear in Le: the lighting solve adds
// them to its transport matrix; ipt/slf_completion.h multiplies them by the solved Le), a seen
// non-emitter's SLF value into `ind`; a cosine ray that lands on another unseen surface adds 0
// (one bounce).
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/rng.h"
#include "fusion/material_field.h"
#include "ipt/emitter_geometry.h"
#include "ipt/emitter_reflection.h"
#include "ipt/surface_light_field.h"
#include "render/brdf.h"
#include "render/ray_scene.h"

namespace iif::ipt {

// Points on surfaces no view saw, each with its path weight and the material there (queried
// once for the whole batch, not per point).
struct UnseenHits {
  std::vector<Vec3f> position, normal, weight;  // normal: the side the light is wanted on
  std::vector<int32_t> object;
  std::vector<MaterialSample> material;
  void clear() { position.clear(), normal.clear(), weight.clear(), object.clear(); }
  bool empty() const { return position.empty(); }
  size_t size() const { return position.size(); }
  void add(const Vec3f& y, const Vec3f& n, uint32_t prim, const Mesh& mesh, const Vec3f& w) {
    position.push_back(y);
    normal.push_back(n);
    weight.push_back(w);
    object.push_back(prim < mesh.object_id.size() ? mesh.object_id[prim] : -1);
  }
  void query(const MaterialField& field) {
    material.resize(size());
    field.query(-1, position.data(), object.data(), size(), material.data());
  }
};

// One estimate of the diffuse radiance hit u reflects along its normal, times its weight.
// emit(e, side, v): emitter e reached on `side` with path weight v.
template <class Emit>
void reflect_unseen(const RayScene& rays, const EmitterGeometry& em, const SurfaceLightField& slf,
                    const UnseenHits& hits, size_t u, float eps, Pcg32& rng, Emit&& emit, Vec3f& ind) {
  const MaterialSample& m = hits.material[u];
  const Vec3f kd = m.albedo * (1.0f - m.metallic);
  const Vec3f n = hits.normal[u];
  const Vec3f origin = hits.position[u] + n * eps;
  const Vec3f w = hits.weight[u] * kd;  // x cos / (pi pdf) below
  if (!em.empty()) {
    const float us = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
    const LightSample ls = em.sample(us, u1, u2);
    const Vec3f d = ls.point - origin;
    const float dist = length(d);
    if (dist > 0 && ls.pdf_area > 0) {
      const Vec3f wi = d / dist;
      const float c = dot(n, wi);
      const float pdf_l = em.pdf_solid_angle(ls.emitter, origin, ls.point, ls.normal);
      if (c > 0 && pdf_l > 0 && !rays.occluded(origin, wi, dist * (1 - 1e-4f) - eps)) {
        const float pdf_b = c * kInvPi;
        emit(ls.emitter, emitter_side(ls.normal, ls.point, origin),
             w * (c * kInvPi * power_heuristic(pdf_l, pdf_b) / pdf_l));
      }
    }
  }
  const float u1 = rng.uniform(), u2 = rng.uniform();
  const Vec3f wi = Frame(n).to_world(sample_cosine_hemisphere(u1, u2));
  const Hit h = rays.intersect(Ray{origin, wi});
  if (!h.valid) return;
  const Vec3f y = rays.hit_position(h);
  const int e = em.of_prim(h.prim);
  if (e >= 0) {  // cos / (pi pdf) = 1 for a cosine sample
    const float pdf_b = std::max(dot(n, wi), 0.0f) * kInvPi;
    emit(e, emitter_side(h.ng, y, origin), w * power_heuristic(pdf_b, em.pdf_solid_angle(e, origin, y, h.ng)));
  } else {
    ind += w * slf.lookup(y);
  }
}

}  // namespace iif::ipt
