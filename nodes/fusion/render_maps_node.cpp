// fusion.render_maps — the material as seen from every training view (METHOD §9 renders)
// -----------------------------------------------------------------------------------------
// Queries the MaterialField at every G-buffer sample of every view (jittered sub-pixel hits;
// set the spp / jitter of the render.gbuffer node that feeds it) and averages per pixel;
// misses count as 0 (background 0). Outputs the maps and a FileSet with
// <folder>/{albedo,roughness,metallic}/<view>.{exr,png} (+ *_scale/<view>.exr with `scales`).
#include "fusion/material_render.h"
#include "iif/registry.h"
#include "scene/scene.h"

namespace iif {
namespace {

NodeDef make_render_maps() {
  NodeSchema s("fusion.render_maps", 1, "renders a MaterialField into per-view albedo/roughness/metallic maps");
  s.input("field", "MaterialField")
      .input("scene", "Scene", "view names for the files")
      .input("gbuffers", "GBuffers", "sub-pixel hits to average (jittered, spp from render.gbuffer)")
      .output("maps", "MaterialMaps")
      .output("files", "FileSet", "EXR + PNG per modality per view")
      .param_bool("scales", false, "also write the Laplace scale heads (uncertainty) as EXR")
      .param_string("folder", std::string("maps"), "output subfolder of the files");
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto field = ctx.require<MaterialField>("field");
    auto scene = ctx.require<Scene>("scene");
    auto g = ctx.require<GBuffers>("gbuffers");
    if (g->views.size() != scene->views.size())
      throw NodeError("gbuffers hold " + std::to_string(g->views.size()) + " views, the scene " +
                      std::to_string(scene->views.size()));
    auto maps = std::make_shared<MaterialMaps>(render_material_maps(*field, *g));
    std::vector<std::string> names;
    for (const auto& v : scene->views) names.push_back(v.name);
    ctx.output("files", std::make_shared<FileSet>(material_map_files(*maps, names, ctx.param<bool>("scales"),
                                                                      ctx.param<std::string>("folder") + "/")));
    ctx.output("maps", maps);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_render_maps);
}  // namespace iif
