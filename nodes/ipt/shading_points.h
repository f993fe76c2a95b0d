// Training pixels -> the points the lighting solve and the transport cache integrate at:
// the pixel-centre hit, its camera-facing normal, the direction to the camera and (for the
// lighting solve) the frozen base material of the field there.
#pragma once
#include <vector>

#include "fusion/material_field.h"
#include "ipt/lighting_solve.h"
#include "ipt/training_pixels.h"
#include "ipt/transport_cache.h"

namespace iif::ipt {

// field may be null: then every point gets BrdfParams{} (grey diffuse-ish default).
std::vector<ShadingPoint> make_shading_points(const Scene& scene, const GBuffers& gbuffers,
                                              const PixelSelection& selection, const MaterialField* field);
std::vector<CachePoint> make_cache_points(const Scene& scene, const GBuffers& gbuffers,
                                          const PixelSelection& selection);
// Base material at the selection's pixels (one query per view).
std::vector<MaterialSample> query_materials(const GBuffers& gbuffers, const PixelSelection& selection,
                                            const MaterialField& field);

}  // namespace iif::ipt
