// export.maps — per-view material maps of the final reconstruction as EXR
// -------------------------------------------------------------------------
// maps/<view>/{albedo,roughness,metallic,emission}.exr (half float, linear; background 0),
// averaged over the G-buffer's sub-pixel samples.
#include "core/image_io.h"
#include "export/surface_maps.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/values.h"
#include "scene/scene.h"

namespace iif {
namespace {

NodeDef make_export_maps() {
  NodeSchema s("export.maps", 1, "per-view albedo/roughness/metallic/emission EXR maps of the final materials");
  s.input("scene", "Scene", "view names")
      .input("field", "MaterialField", "final materials")
      .input("gbuffers", "GBuffers")
      .optional_input("emitters", "EmitterSet")
      .output("files", "FileSet", "maps/<view>/<modality>.exr")
      .param_string("folder", std::string("maps"), "folder in the output folder");
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto field = ctx.require<MaterialField>("field");
    auto gb = ctx.require<GBuffers>("gbuffers");
    auto em = ctx.input_as<ipt::EmitterSet>("emitters");
    if (gb->views.size() != scene->views.size()) throw NodeError("gbuffers and scene differ in view count");
    std::string folder = ctx.param<std::string>("folder");
    std::vector<FileSet::File> files;
    Emitters none;
    for (size_t v = 0; v < scene->views.size(); ++v) {
      ctx.check_cancelled();
      SurfaceMaps m = render_surface_maps(gb->views[v], *field, int(v), em ? em->emitters : none);
      std::string base = folder + "/" + scene->views[v].name + "/";
      files.push_back({base + "albedo.exr", encode_exr(m.albedo)});
      files.push_back({base + "roughness.exr", encode_exr(m.roughness)});
      files.push_back({base + "metallic.exr", encode_exr(m.metallic)});
      files.push_back({base + "emission.exr", encode_exr(m.emission)});
    }
    ctx.output("files", std::make_shared<FileSet>(std::move(files)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_export_maps);
}  // namespace iif
