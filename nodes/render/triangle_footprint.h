// Where in a view a few triangles can appear: the pixels a sub-pixel ray must be cast through to
// find every hit on them. Emission maps (export/emission_map.h) trace only these pixels: every
// other pixel of the map is exactly 0, and emitters cover a few percent of a view, so the map
// costs O(emitter pixels) instead of O(pixels) (at the method's 200 views of 640 x 320 the full
// trace was ~250 s of eval.render_metrics; docs/benchmarks.md).
#pragma once
#include <cstdint>
#include <vector>

#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif {

// Every pixel whose square, grown by a pixel on each side against the rounding of camera rays and
// of the projection, meets the projection of one of `triangles`: a camera ray through a pixel
// outside the mask cannot hit one of them. In front of the camera the test is exact for the
// grown square (separating axes: the square's two and the triangle's three edge normals). A
// triangle wholly behind the camera gets no pixels; one that reaches the camera plane (a vertex at
// z <= 0 within rounding, where the projection does not bound it) the whole image.
PixelMask triangle_footprint(const Mesh& mesh, const Camera& camera, const std::vector<uint32_t>& triangles);

}  // namespace iif
