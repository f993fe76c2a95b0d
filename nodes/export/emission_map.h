// Per-view emission maps of an emitter set, rendered like the evaluation protocol renders
// materials (docs/method.md §11.1): each pixel averages the emitted radiance of its sub-pixel hits'
// triangles (0 where the surface does not emit, background 0), so the map is comparable with
// the scene's Emit ground truth.
#pragma once
#include "core/image.h"
#include "render/gbuffer.h"
#include "render/path_tracer.h"
#include "render/ray_scene.h"

namespace iif {

// Rays cast on the fly, through the pixels the emitters can cover only (render/triangle_footprint.h:
// the rest are 0 without a ray); `view` picks the view's sub-pixel stream.
Image render_emission_map(const RayScene& rays, const Camera& camera, const SubpixelSampling& sampling, size_t view,
                          const Emitters& emitters);

}  // namespace iif
