// export.gltf — the reconstructed scene as glTF 2.0 binary (scene.glb)
// ----------------------------------------------------------------------
// Metallic-roughness materials baked into a per-triangle texture atlas (base colour, metallic-
// roughness, emission); one primitive and material per object. Why textures and not vertex
// colours, and the exact layout: export/gltf_writer.h and docs/export.md.
#include "export/gltf_writer.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/values.h"

namespace iif {
namespace {

// The node's parameters: the writer's options, where two of the node's defaults are its own
// (an atlas of 2^20 texels, AtlasOptions' is 2^21; z_up on, GltfOptions' is off), and the file name.
struct ExportGltfOptions : GltfOptions {
  ExportGltfOptions() {
    atlas.texel_budget = 1 << 20;
    z_up = true;
  }
  std::string name = "scene.glb";
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<ExportGltfOptions>& export_gltf_params() {
  using O = ExportGltfOptions;
  static const auto params =
      ParamBinder<O>()
          .param_string("name", &O::name, "file name in the output folder")
          .param_int("texel_budget", field_path(&O::atlas, &AtlasOptions::texel_budget), 1 << 10, 1 << 26,
                     "total texels of the atlas tiles")
          .param_int("max_tile", field_path(&O::atlas, &AtlasOptions::max_tile), 4, 4096, "largest tile side (texels)")
          .param_bool("z_up", &O::z_up, "rotate a z-up scene into glTF's y-up frame");
  return params;
}

NodeDef make_export_gltf() {
  NodeSchema s("export.gltf", 1, "reconstructed scene as glTF 2.0 (.glb) with baked metallic-roughness textures");
  s.input("scene", "Scene")
      .input("field", "MaterialField", "final materials")
      .optional_input("emitters", "EmitterSet")
      .output("files", "FileSet", "the .glb file");
  export_gltf_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto field = ctx.require<MaterialField>("field");
    auto em = ctx.input_as<ipt::EmitterSet>("emitters");
    const ExportGltfOptions o = export_gltf_params().fill(ctx);
    GltfStats st;
    auto bytes = write_glb(scene->mesh, *field, em ? em->emitters : Emitters{}, o, &st);
    ctx.metric("atlas_width", st.atlas_width);
    ctx.metric("atlas_height", st.atlas_height);
    ctx.metric("bytes", double(st.bytes));
    ctx.output("files", std::make_shared<FileSet>(std::vector<FileSet::File>{{o.name, std::move(bytes)}}));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_export_gltf);
}  // namespace iif
