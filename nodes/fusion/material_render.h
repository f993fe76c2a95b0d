// Rendering a MaterialField into per-view maps: each pixel is the average of the field at its
// sub-pixel hits; samples that miss contribute 0, so background is 0 and silhouettes are
// anti-aliased like the ground-truth renders (docs/method.md §11.1).
#pragma once
#include <vector>

#include "fusion/material_field.h"
#include "fusion/material_maps.h"
#include "iif/values.h"
#include "render/gbuffer.h"
#include "render/ray_scene.h"
#include "scene/scene.h"

namespace iif {

// Casts the sub-pixel rays of every view on the fly (trace_view_rows: nothing stored). With
// base_maps (only for a field with a transform_base(), else std::invalid_argument), also the maps
// of that base from the same sub-pixel hits, the network queried once per hit; both are
// identical to rendering each field alone with the same sampling (seed included).
// Scale heads: kept (the six images of ViewMaps) or left empty, which halves the maps' memory
// (10 -> 5 floats a pixel: 1.6 GB per map set at 200 views of 640 x 320).
enum class MapScales { Keep, Drop };
MaterialMaps render_material_maps(const MaterialField& field, const Scene& scene, const RayScene& rays,
                                  const SubpixelSampling& sampling, MaterialMaps* base_maps = nullptr,
                                  MapScales scales = MapScales::Keep);
// The same average over precomputed samples (render.gbuffer).
MaterialMaps render_material_maps(const MaterialField& field, const GBuffers& gbuffers);

// EXR (linear, half) and PNG (8-bit linear, as the candidates) per modality per view:
// <prefix><modality>/<view name>.{exr,png}, modality in albedo, roughness, metallic (+ *_scale EXR).
std::vector<FileSet::File> material_map_files(const MaterialMaps& maps, const std::vector<std::string>& view_names,
                                              bool with_scales, const std::string& prefix = "maps/");

}  // namespace iif
