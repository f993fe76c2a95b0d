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
//   scales   also keep the Laplace scale heads (uncertainty) in the maps and write them as EXR
//   folder   output subfolder of the files
// Outputs the maps and a FileSet with <folder>/{albedo,roughness,metallic}/<view>.{exr,png}
// (+ *_scale/<view>.exr with `scales`). With the optional input `base` (v4), also `base_maps`:
// that second field rendered from the same sub-pixel hits. When `field` is a pointwise transform
// of `base`, or a chain of them (the parameter fit's per-object affine over the fused field:
// graphs/iif.json's final_maps, whose base_maps are the fused field's maps; the albedo
// refinement's cells over that fit), the network is queried once per hit
// for both, at half the queries (both maps share this node's sub-pixel positions, so base_maps
// is what a render_maps of the base with this node's seed gives, bit for bit); otherwise base is
// rendered on its own, from the same positions. Without `base`, base_maps holds no views.
// The maps hold the Laplace scale heads only with `scales` (v5; before, always): nothing in the
// shipped graphs reads them, and they are half of the maps' memory.
// Adaptive samples (v6, `probe_spp` 4, `probe_tolerance` 0.05): every pixel is first traced with
// 4 probes; a pixel away from object boundaries and silhouettes whose probes agree within 0.05 in
// every channel is their mean, every other pixel gets the `spp` samples, bit for bit those of a
// non-adaptive render (fusion/material_render.h). Chosen on the tune scenes: gt_affine and
// albedo_psnr within 0.005 dB, SSIM within 0.001 of 64 samples everywhere (16 everywhere: 0.009
// dB, 0.0004), with 41 % (demo) and 20 % (studio) of the pixels at `spp`; final_maps 27 % and
// 51 % faster (docs/evaluation.md, "Adaptive sub-pixel samples"). probe_spp 0 renders as v5.
// Metric full_spp_fraction: the share of pixels at `spp`.
#include "fusion/material_render.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "render/subpixel_params.h"
#include "scene/scene.h"

namespace iif {
namespace {

// Whether two fields are the same: after a cache load the transform's base and the graph's fused
// field are equal copies, not one object, so compare content hashes (computed once per value).
bool same_field(const MaterialField& a, const MaterialField& b) { return &a == &b || a.content_hash() == b.content_hash(); }

// The node's own parameters (the sub-pixel sampling ones are render/subpixel_params.h's).
struct RenderMapsOptions {
  bool scales = false;
  int64_t probe_spp = 4;
  double probe_tolerance = 0.05;
  std::string folder = "maps";
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<RenderMapsOptions>& render_maps_params() {
  using O = RenderMapsOptions;
  static const auto params = ParamBinder<O>()
                                 .param_bool("scales", &O::scales,
                                             "also keep the Laplace scale heads (uncertainty) in the maps and write them as EXR")
                                 .param_int("probe_spp", &O::probe_spp, 0, 4096,
                                            "adaptive sampling: every pixel first gets this many samples, and only pixels "
                                            "at an object boundary or whose probes disagree get `spp` (0: all pixels get `spp`)")
                                 .param_float("probe_tolerance", &O::probe_tolerance, 0.0, std::nullopt,
                                               "with probes: the largest difference between a pixel's probes, in any "
                                               "channel, that keeps the pixel at its probes' mean")
                                 .param_string("folder", &O::folder, "output subfolder of the files");
  return params;
}

NodeDef make_render_maps() {
  NodeSchema s("fusion.render_maps", 6, "renders a MaterialField into per-view albedo/roughness/metallic maps");
  add_subpixel_params(s, "", 16);
  s.input("field", "MaterialField")
      .optional_input("base", "MaterialField",
                      "a second field rendered from the same hits (base_maps); when `field` transforms it pointwise, "
                      "the network is queried once per hit for both")
      .input("scene", "Scene", "mesh (for the sub-pixel rays) and posed views")
      .output("maps", "MaterialMaps")
      .output("base_maps", "MaterialMaps",
              "the maps of input `base` from the same hits (no views when `base` is not connected)")
      .output("files", "FileSet", "EXR + PNG per modality per view");
  render_maps_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto field = ctx.require<MaterialField>("field");
    auto scene = ctx.require<Scene>("scene");
    const SubpixelSampling sampling = subpixel_sampling_params(ctx);
    const RenderMapsOptions o = render_maps_params().fill(ctx);
    const auto rays = ray_scene_for_node(scene->mesh);
    auto base_field = ctx.input_as<MaterialField>("base");
    auto base = std::make_shared<MaterialMaps>();  // filled by the one-pass render, or replaced below
    const bool one_pass = base_field && field->transform_base() && same_field(*field->transform_base(), *base_field);
    MapRenderOptions render;
    render.scales = o.scales ? MapScales::Keep : MapScales::Drop;
    render.probe_spp = int(o.probe_spp);
    render.probe_tolerance = float(o.probe_tolerance);
    if (render.probe_spp > 0 && render.probe_spp < sampling.spp)
      require_square_spp(sampling.pattern, render.probe_spp, "probe_spp");
    MapRenderCounts counts;
    auto maps = std::make_shared<MaterialMaps>(
        render_material_maps(*field, *scene, *rays, sampling, one_pass ? base.get() : nullptr, render, &counts));
    if (base_field && !one_pass) {
      ctx.info("input 'base' is not the field 'field' transforms: rendered on its own");
      base = std::make_shared<MaterialMaps>(render_material_maps(*base_field, *scene, *rays, sampling, nullptr, render));
    }
    ctx.metric("full_spp_fraction", counts.pixels ? double(counts.full_pixels) / double(counts.pixels) : 0.0);
    std::vector<std::string> names;
    for (const auto& v : scene->views) names.push_back(v.name);
    ctx.output("files", std::make_shared<FileSet>(material_map_files(*maps, names, o.scales, o.folder + "/")));
    ctx.output("maps", maps);
    ctx.output("base_maps", base);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_render_maps);
}  // namespace iif
