// The transport cache's own Embree scene for its secondary rays: hemisphere rays from one
// point, hundreds per point, a third of a billion per demo run. Two Embree settings make them
// ~1.5x faster than RayScene::intersect_many, which is tuned for camera rays
// (docs/benchmarks.md, transport cache section, measured on the demo scene):
//  - incoherent packets: intersect_many passes RTC_INTERSECT_CONTEXT_FLAG_COHERENT, which sends
//    rtcIntersect16 down Embree's frustum (coherent) traversal; a hemisphere of directions has
//    no common frustum, and that path is ~1.5x slower than the default hybrid traversal;
//  - Embree's default build quality and no robust flag (a rare miss exactly on a shared edge
//    costs one Monte-Carlo sample), the fastest raw build for these rays in the bench.
// Only what the cache reads comes back: primitive, t and barycentrics per lane, no Hit.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>

#include "core/math.h"
#include "scene/scene.h"

namespace iif::ipt {

// Up to 16 hits, structure of arrays: prim < 0 is a miss.
struct CacheHits16 {
  alignas(64) int32_t prim[16];
  alignas(64) float t[16];
  alignas(64) float u[16];
  alignas(64) float v[16];
};

class CacheRayScene {
 public:
  explicit CacheRayScene(const Mesh& mesh);  // throws on an empty mesh or a bad index
  ~CacheRayScene();
  CacheRayScene(const CacheRayScene&) = delete;
  CacheRayScene& operator=(const CacheRayScene&) = delete;

  // Closest hits of rays[0 .. n), n <= 16, in (tnear, inf): one rtcIntersect16.
  void intersect16(const Ray* rays, size_t n, CacheHits16& out, float tnear = 0.0f) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace iif::ipt
