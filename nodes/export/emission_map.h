// Per-view emission maps of an emitter set, rendered like the evaluation protocol renders
// materials (docs/method.md §11.1): each pixel averages the emitted radiance of its sub-pixel hits'
// triangles (0 where the surface does not emit, background 0), so the map is comparable with
// the scene's Emit ground truth.
#pragma once
#include <vector>

#include "core/image.h"
#include "render/emitters.h"
#include "render/gbuffer.h"
#include "render/ray_scene.h"

namespace iif {

// The emitters prepared once for the maps of every view of a scene (a radiance slot per mesh
// triangle, so the per-sample lookup is an index, not a hash). Both must outlive it.
class EmissionMapper {
 public:
  EmissionMapper(const RayScene& rays, const Emitters& emitters);

  // Rays cast on the fly, through the pixels the emitters can cover only
  // (render/triangle_footprint.h: the rest are 0 without a ray); `view` picks the view's
  // sub-pixel stream.
  Image render(const Camera& camera, const SubpixelSampling& sampling, size_t view) const;

 private:
  const RayScene& rays_;
  const Emitters& emitters_;
  std::vector<int32_t> slot_;  // per mesh triangle: its index in emitters_ (the last if repeated), -1 none
};

}  // namespace iif
