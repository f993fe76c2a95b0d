// export.gltf — the reconstructed scene as glTF 2.0 binary (scene.glb)
// ----------------------------------------------------------------------
// Metallic-roughness materials baked into a per-triangle texture atlas (base colour, metallic-
// roughness, emission); one primitive and material per object. Why textures and not vertex
// colours, and the exact layout: export/gltf_writer.h and docs/export.md.
#include "export/gltf_writer.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/values.h"

namespace iif {
namespace {

NodeDef make_export_gltf() {
  NodeSchema s("export.gltf", 1, "reconstructed scene as glTF 2.0 (.glb) with baked metallic-roughness textures");
  s.input("scene", "Scene")
      .input("field", "MaterialField", "final materials")
      .optional_input("emitters", "EmitterSet")
      .output("files", "FileSet", "the .glb file")
      .param_string("name", std::string("scene.glb"), "file name in the output folder")
      .param_int("texel_budget", 1 << 20, 1 << 10, 1 << 26, "total texels of the atlas tiles")
      .param_int("max_tile", 256, 4, 4096, "largest tile side (texels)")
      .param_bool("z_up", true, "rotate a z-up scene into glTF's y-up frame");
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto field = ctx.require<MaterialField>("field");
    auto em = ctx.input_as<ipt::EmitterSet>("emitters");
    GltfOptions o;
    o.atlas.texel_budget = ctx.param<int64_t>("texel_budget");
    o.atlas.max_tile = int(ctx.param<int64_t>("max_tile"));
    o.z_up = ctx.param<bool>("z_up");
    GltfStats st;
    auto bytes = write_glb(scene->mesh, *field, em ? em->emitters : Emitters{}, o, &st);
    ctx.metric("atlas_width", st.atlas_width);
    ctx.metric("atlas_height", st.atlas_height);
    ctx.metric("bytes", double(st.bytes));
    ctx.output("files", std::make_shared<FileSet>(std::vector<FileSet::File>{{ctx.param<std::string>("name"), std::move(bytes)}}));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_export_gltf);
}  // namespace iif
