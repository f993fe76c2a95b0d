// fusion.render_maps — the material as seen from every training view (docs/method.md §11.1 renders)
// -----------------------------------------------------------------------------------------
// Casts `spp` sub-pixel rays per pixel into the scene mesh on the fly (Embree, row by row: no
// stored G-buffer, so memory does not grow with spp or the number of views), queries the
// MaterialField at every hit and averages per pixel; misses count as 0 (background 0).
// The default, 16 stratified samples (v3; 64 before, as the synthetic ground truth is rendered),
// is where the metrics have converged: against 256 samples, eval.materials' albedo PSNR, gt_affine
// PSNR and SSIM move by at most 0.01 dB / 0.001 on the demo and on the studio room, fused and
// final, and roughness/metallic L2 by under 1e-5, at a quarter of the field queries (the maps
// were the largest single cost of a demo run; docs/evaluation.md, "Sub-pixel samples of the
// material maps"). Sub-pixel positions come from a PCG32 stream per pixel seeded by (graph
// seed, view, pixel).
//
// Parameters
//   spp      sub-pixel samples per pixel (default 16; a square for "stratified")
//   pattern  stratified (default) | uniform | centre
//   scales   also write the Laplace scale heads (uncertainty) as EXR
//   folder   output subfolder of the files
// Outputs the maps and a FileSet with <folder>/{albedo,roughness,metallic}/<view>.{exr,png}
// (+ *_scale/<view>.exr with `scales`).
#include "fusion/material_render.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "render/subpixel_params.h"
#include "scene/scene.h"

namespace iif {
namespace {

// The node's own parameters (the sub-pixel sampling ones are render/subpixel_params.h's).
struct RenderMapsOptions {
  bool scales = false;
  std::string folder = "maps";
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<RenderMapsOptions>& render_maps_params() {
  using O = RenderMapsOptions;
  static const auto params = ParamBinder<O>()
                                 .param_bool("scales", &O::scales, "also write the Laplace scale heads (uncertainty) as EXR")
                                 .param_string("folder", &O::folder, "output subfolder of the files");
  return params;
}

NodeDef make_render_maps() {
  NodeSchema s("fusion.render_maps", 3, "renders a MaterialField into per-view albedo/roughness/metallic maps");
  add_subpixel_params(s, "", 16);
  s.input("field", "MaterialField")
      .input("scene", "Scene", "mesh (for the sub-pixel rays) and posed views")
      .output("maps", "MaterialMaps")
      .output("files", "FileSet", "EXR + PNG per modality per view");
  render_maps_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto field = ctx.require<MaterialField>("field");
    auto scene = ctx.require<Scene>("scene");
    const SubpixelSampling sampling = subpixel_sampling_params(ctx);
    const RenderMapsOptions o = render_maps_params().fill(ctx);
    const auto rays = ray_scene_for_node(scene->mesh);
    auto maps = std::make_shared<MaterialMaps>(render_material_maps(*field, *scene, *rays, sampling));
    std::vector<std::string> names;
    for (const auto& v : scene->views) names.push_back(v.name);
    ctx.output("files", std::make_shared<FileSet>(material_map_files(*maps, names, o.scales, o.folder + "/")));
    ctx.output("maps", maps);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_render_maps);
}  // namespace iif
