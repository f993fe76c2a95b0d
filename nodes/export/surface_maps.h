// Per-view material maps of a MaterialField (and emission of an emitter set), rendered through a
// view's G-buffer: each pixel averages its sub-pixel samples, background is 0 (METHOD §9).
#pragma once
#include "core/image.h"
#include "fusion/material_field.h"
#include "render/gbuffer.h"
#include "render/path_tracer.h"

namespace iif {

struct SurfaceMaps {
  Image albedo;     // RGB, linear
  Image roughness;  // 1 channel
  Image metallic;   // 1 channel
  Image emission;   // RGB linear radiance (0 where the surface does not emit)
};

// `view` is passed to the field (the per-view raw-candidate baseline needs it; -1 = novel camera).
SurfaceMaps render_surface_maps(const GBuffer& gbuffer, const MaterialField& field, int view, const Emitters& emitters);

// Emission only (no field queries): the emitter radiance of each sample's triangle, averaged.
Image render_emission_map(const GBuffer& gbuffer, const Emitters& emitters);

}  // namespace iif
