// export.maps — per-view material maps of the final reconstruction as EXR
// -------------------------------------------------------------------------
// maps/<view>/{albedo,roughness,metallic,emission}.exr (half float, linear; background 0).
// The materials are the maps fusion.render_maps rendered (input `maps`: no second render of the
// field); the emission map averages the emitters' radiance over `spp` sub-pixel rays cast on
// the fly (stratified by default, as the material maps and the synthetic ground truth).
#include "core/image_io.h"
#include "export/emission_map.h"
#include "fusion/material_maps.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/values.h"
#include "render/subpixel_params.h"
#include "scene/scene.h"

#include <tbb/parallel_for.h>

namespace iif {
namespace {

// The node's own parameter (the sub-pixel sampling ones are render/subpixel_params.h's).
struct ExportMapsOptions {
  std::string folder = "maps";
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<ExportMapsOptions>& export_maps_params() {
  static const auto params =
      ParamBinder<ExportMapsOptions>().param_string("folder", &ExportMapsOptions::folder, "folder in the output folder");
  return params;
}

NodeDef make_export_maps() {
  NodeSchema s("export.maps", 2, "per-view albedo/roughness/metallic/emission EXR maps of the final materials");
  add_subpixel_params(s);
  s.input("scene", "Scene", "mesh and views")
      .input("maps", "MaterialMaps", "the final materials rendered per view (fusion.render_maps)")
      .optional_input("emitters", "EmitterSet")
      .output("files", "FileSet", "maps/<view>/<modality>.exr");
  export_maps_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto maps = ctx.require<MaterialMaps>("maps");
    auto em = ctx.input_as<ipt::EmitterSet>("emitters");
    if (maps->views.size() != scene->views.size())
      throw NodeError("maps hold " + std::to_string(maps->views.size()) + " views, the scene " +
                      std::to_string(scene->views.size()));
    const SubpixelSampling sampling = subpixel_sampling_params(ctx);
    const auto rays = ray_scene_for_node(scene->mesh);
    const std::string folder = export_maps_params().fill(ctx).folder;
    std::vector<FileSet::File> files(4 * scene->views.size());
    const Emitters none;
    const EmissionMapper emission(*rays, em ? em->emitters : none);
    // Views in parallel (an image's EXR encoding is serial). Each view's four files keep their
    // slots, so the FileSet does not depend on the threads.
    tbb::parallel_for(size_t(0), scene->views.size(), [&](size_t v) {
      ctx.check_cancelled();
      const ViewMaps& m = maps->views[v];
      const std::string base = folder + "/" + scene->views[v].name + "/";
      files[4 * v] = {base + "albedo.exr", encode_exr(m.albedo)};
      files[4 * v + 1] = {base + "roughness.exr", encode_exr(m.roughness)};
      files[4 * v + 2] = {base + "metallic.exr", encode_exr(m.metallic)};
      files[4 * v + 3] = {base + "emission.exr", encode_exr(emission.render(scene->views[v].camera, sampling, v))};
    });
    ctx.output("files", std::make_shared<FileSet>(std::move(files)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_export_maps);
}  // namespace iif
