// relight.truth — ground truth of a relighting edit, from the synthetic generator
// ---------------------------------------------------------------------------------
// Rebuilds the synthetic room of `seed` (synth::make_room: the generator's true procedural
// materials and emitters), checks that its mesh is the scene's, applies the same emitter edits
// and path-traces the same cameras. Only for scenes made by `iif scene make` / synth.make_scene
// with that seed; a mesh mismatch is an error naming both triangle counts.
#include "iif/registry.h"
#include "relight/relight_render.h"
#include "relight/true_room.h"

namespace iif {
namespace {

NodeDef make_relight_truth() {
  NodeSchema s("relight.truth", 3, "ground-truth relighting of a synthetic scene (true materials and emitters)");
  s.input("scene", "Scene", "the synthetic scene (mesh and cameras)")
      .output("images", "Tensor", "[N, H, W, 3] linear radiance")
      .output("files", "FileSet", "<folder>/<view>.exr and .png");
  relight_params(s)
      .param_int("seed", 0, 0, {}, "seed the synthetic scene was made with")
      .param_string("folder", std::string("relight/truth"), "output folder");
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    synth::SynthRoom room = true_room(*scene, ctx.param<int64_t>("seed"));
    // Roles resolve against the true emitters here (and against the solved ones in
    // relight.render): a graph comparing the two should name objects unless the ranking is clear.
    auto edits = parse_emitter_edits(ctx.params().at("edits"), scene->mesh, room.emitters);
    for (const EmitterEdit& e : edits)
      if (!e.note.empty()) ctx.warn(e.note);
    auto frames = render_relit(*scene, selected_views(ctx, *scene), *room.materials, room.emitters,
                               edits, relight_options(ctx), ctx.param<std::string>("folder"), &ctx);
    ctx.output("images", frames.images);
    ctx.output("files", std::make_shared<FileSet>(std::move(frames.files)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_relight_truth);
}  // namespace iif
