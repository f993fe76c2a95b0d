// relight.render — the reconstruction under edited lighting
// ------------------------------------------------------------
// Path-traces the reconstructed scene (final MaterialField baked into triangle tiles, solved
// emitters) from training cameras after emitter edits: switch off / rescale / set an object's
// emitters (by object name or id, or by role: all, brightest_emitter, dimmest_emitter), add an area light or a point light
// (relight/emitter_edit.h); roles are resolved against the solved emitters. Outputs the frames as a
// Tensor [N, H, W, 3] (for relight.compare) and relight/<view>.{exr,png}.
#include "fusion/baked_materials.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "ipt/values.h"
#include "relight/relight_render.h"

namespace iif {
namespace {

// The node's own parameters (the shared ones are relight_params'): the bake's options, with a
// smaller atlas by default (2^18 texels; AtlasOptions' is 2^21), and the output folder.
struct RelightRenderOptions {
  AtlasOptions atlas = [] {
    AtlasOptions a;
    a.texel_budget = 1 << 18;
    return a;
  }();
  std::string folder = "relight/ours";
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<RelightRenderOptions>& relight_render_params() {
  using O = RelightRenderOptions;
  static const auto params =
      ParamBinder<O>()
          .param_int("texel_budget", field_path(&O::atlas, &AtlasOptions::texel_budget), 1 << 10, 1 << 26,
                     "texels of the material bake")
          .param_string("folder", &O::folder, "output folder");
  return params;
}

NodeDef make_relight() {
  NodeSchema s("relight.render", 3, "path-traced relighting of the reconstruction with edited emitters");
  s.input("scene", "Scene", "mesh and cameras")
      .input("field", "MaterialField", "final materials")
      .input("emitters", "EmitterSet")
      .output("images", "Tensor", "[N, H, W, 3] linear radiance")
      .output("files", "FileSet", "<folder>/<view>.exr and .png");
  relight_render_params().declare(relight_params(s));
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto field = ctx.require<MaterialField>("field");
    auto em = ctx.require<ipt::EmitterSet>("emitters");
    auto edits = parse_emitter_edits(ctx.params().at("edits"), scene->mesh, em->emitters);
    for (const EmitterEdit& e : edits)
      if (!e.note.empty()) ctx.warn(e.note);
    const RelightRenderOptions o = relight_render_params().fill(ctx);
    BakedMaterials baked(scene->mesh, *field, o.atlas);
    auto frames = render_relit(*scene, selected_views(ctx, *scene), baked, em->emitters, edits,
                               relight_options(ctx), o.folder, &ctx);
    ctx.output("images", frames.images);
    ctx.output("files", std::make_shared<FileSet>(std::move(frames.files)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_relight);
}  // namespace iif
