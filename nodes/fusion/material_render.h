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
struct MapRenderOptions {
  MapScales scales = MapScales::Keep;
  // Adaptive sampling (docs/evaluation.md, "Adaptive sub-pixel samples"): 0 (or >= spp) gives every
  // pixel sampling.spp samples. Otherwise every pixel is first traced with probe_spp samples (a
  // square for the stratified pattern, drawn from their own stream); a pixel whose probes, and its
  // four neighbours' probes, all saw one object (or all missed), and whose probes' answers agree
  // within probe_tolerance in every channel (albedo, roughness, metallic), is the field's mean over
  // its probes; every other pixel (object boundaries, silhouettes, texture) gets the sampling.spp
  // samples of the non-adaptive render, bit for bit.
  int probe_spp = 0;
  float probe_tolerance = 0.05f;
};
struct MapRenderCounts {
  size_t pixels = 0;       // of every view
  size_t full_pixels = 0;  // those rendered at sampling.spp (all of them without probes)
};
// The probes' sampling: probe_spp samples of sampling's pattern from a stream of their own, so an
// interior pixel of the adaptive render is, bit for bit, its pixel in a render with this sampling.
SubpixelSampling probe_sampling(const SubpixelSampling& sampling, int probe_spp);
MaterialMaps render_material_maps(const MaterialField& field, const Scene& scene, const RayScene& rays,
                                  const SubpixelSampling& sampling, MaterialMaps* base_maps = nullptr,
                                  const MapRenderOptions& options = {}, MapRenderCounts* counts = nullptr);
// The same average over precomputed samples (render.gbuffer).
MaterialMaps render_material_maps(const MaterialField& field, const GBuffers& gbuffers);

// EXR (linear, half) and PNG (8-bit linear, as the candidates) per modality per view:
// <prefix><modality>/<view name>.{exr,png}, modality in albedo, roughness, metallic (+ *_scale EXR).
std::vector<FileSet::File> material_map_files(const MaterialMaps& maps, const std::vector<std::string>& view_names,
                                              bool with_scales, const std::string& prefix = "maps/");

}  // namespace iif
