// Embree 3 acceleration structure over the scene mesh: closest-hit and occlusion queries.
// Thread-safe for queries after construction. Worker threads should call enable_ftz_daz()
// once (Embree's recommendation for speed with denormals).
#pragma once
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>

#include "core/math.h"
#include "scene/scene.h"

namespace iif {

struct Hit {
  bool valid = false;
  float t = 0;
  uint32_t prim = 0;  // triangle index into Mesh::triangles
  float u = 0, v = 0;  // barycentrics as Embree reports them
  Vec3f ng;            // unit geometric normal (not flipped)
};

void enable_ftz_daz();  // sets MXCSR flush-to-zero / denormals-are-zero on the calling thread

// FTZ/DAZ on the calling thread while alive; the previous MXCSR is restored afterwards, so a
// parallel body can use it without changing the floating-point mode of the thread it borrowed.
class FtzDazScope {
 public:
  FtzDazScope();
  ~FtzDazScope();
  FtzDazScope(const FtzDazScope&) = delete;
  FtzDazScope& operator=(const FtzDazScope&) = delete;

 private:
  unsigned saved_ = 0;
};

// Throws std::invalid_argument ("<who>: ...") for a mesh Embree cannot build: no triangles or
// vertices, or a vertex index out of range. Every Embree scene of the project checks with it.
void check_ray_mesh(const Mesh& mesh, const char* who);

class RayScene {
 public:
  explicit RayScene(const Mesh& mesh);  // throws on an empty mesh
  // robust = false builds without RTC_SCENE_FLAG_ROBUST: Embree's faster traversal, which may
  // rarely miss a hit exactly on a shared edge. For Monte-Carlo secondary rays where that does
  // not matter (the transport cache); everything else uses the robust default.
  RayScene(const Mesh& mesh, bool robust);
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  Hit intersect(const Ray& ray, float tnear = 0.0f, float tfar = std::numeric_limits<float>::infinity()) const;
  bool occluded(const Vec3f& origin, const Vec3f& dir, float tfar, float tnear = 0.0f) const;
  // n rays at once (rtcIntersect16 under the hood where it pays), in packets of kPacket
  // consecutive rays from rays[0]: the same ray in another packet can, at an exact tie between
  // two triangles, come back with the other one.
  static constexpr size_t kPacket = 16;
  void intersect_many(const Ray* rays, Hit* hits, size_t n, float tnear = 0.0f) const;

  // Unit normal of a triangle from its winding, (p1 - p0) x (p2 - p0); Hit::ng is this value.
  const Vec3f& triangle_normal(uint32_t prim) const;
  // Hit point from the barycentrics (more accurate than origin + t * dir far from the origin).
  Vec3f hit_position(const Hit& hit) const;

  const Mesh& mesh() const { return mesh_; }
  Vec3f bounds_min() const { return lo_; }
  Vec3f bounds_max() const { return hi_; }
  float scene_epsilon() const { return eps_; }  // ray offset for secondary rays, scaled to the scene

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const Mesh& mesh_;
  Vec3f lo_, hi_;
  float eps_ = 1e-4f;
};

}  // namespace iif
