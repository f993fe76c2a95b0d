// The light emitters reflect. The published lighting solve and cache give a ray that hits an
// emitter the emitter's Le only (docs/method.md §6.3, §7.2, §13), but an emitting surface is also a
// surface: the generator's (and a real lamp's) shade reflects the room. On the demo a lamp shade of
// albedo 0.9 in a corner lit by itself sends out Le + 6 % where the cameras see it (HDR / Emit
// truth) and more on its wall-facing sides; a solve that ignores this puts the reflection into Le
// (the lamp came out 15-25 % too bright with exact materials and response), and a re-render, whose
// path tracer reflects off the emitter's material as well, counts it twice
// (docs/inverse-rendering.md, "The lighting solve against the truth").
//
// Model: per emitter triangle and side (0: the side its geometric normal points to, 1: the other),
// the mean diffuse reflection over the triangle, k_d * mean(L_in) with cosine-sampled L_in: the
// SLF where the ray hits a non-emitter, another emitter's Le where it hits one (kept as weights so
// the lighting solve stays linear in Le), 0 on a miss. Specular reflection (F0 ~ 0.04 of a
// dielectric shade) and a second reflection are left out. k_d = albedo (1 - metallic) of the
// frozen field at the sample points.
#pragma once
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "fusion/material_field.h"
#include "ipt/emitter_geometry.h"
#include "ipt/surface_light_field.h"
#include "render/ray_scene.h"

namespace iif::ipt {

struct EmitterReflection {
  // [side][e]: reflected SLF light, and the (emitter, weight) pairs whose Le it reflects.
  std::array<std::vector<Vec3f>, 2> slf;
  std::array<std::vector<std::vector<std::pair<uint32_t, Vec3f>>>, 2> from_emitters;
  bool empty() const { return slf[0].empty(); }
  // Le_e + reflection of side `side`, for known emission le (one per emitter).
  Vec3f outgoing(int e, int side, const std::vector<Vec3f>& le) const;
  // outgoing() of every emitter and side: what a ray that hits emitter e on `side` carries.
  std::array<std::vector<Vec3f>, 2> outgoing_all(const std::vector<Vec3f>& le) const;
};

// Side of emitter triangle e's hit at point y seen from `from` (0: the normal's side).
inline int emitter_side(const Vec3f& normal, const Vec3f& y, const Vec3f& from) { return dot(normal, from - y) >= 0 ? 0 : 1; }

// samples: cosine rays per triangle and side (0 = no reflection: an empty result).
EmitterReflection emitter_reflection(const RayScene& rays, const EmitterGeometry& emitters, const SurfaceLightField& slf,
                                     const MaterialField& materials, int samples, uint64_t seed);

}  // namespace iif::ipt
