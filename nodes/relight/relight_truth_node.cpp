// relight.truth — ground truth of a relighting edit, from the synthetic generator
// ---------------------------------------------------------------------------------
// Rebuilds the synthetic room of `seed` (synth::make_room: the generator's true procedural
// materials and emitters), checks that its mesh is the scene's, applies the same emitter edits
// and path-traces the same cameras. Only for scenes made by `iif scene make` / synth.make_scene
// with that seed; a mesh mismatch is an error naming both triangle counts.
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "relight/relight_render.h"
#include "relight/true_room.h"

namespace iif {
namespace {

// The node's own parameters (the shared ones are relight_params'). The seed is unsigned, as
// synth.make_scene's is (an int64_t field would refuse the seeds above 2^63 that make_scene accepts).
struct RelightTruthOptions {
  uint64_t seed = 0;
  std::string folder = "relight/truth";
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<RelightTruthOptions>& relight_truth_params() {
  using O = RelightTruthOptions;
  static const auto params = ParamBinder<O>()
                                 .param_int("seed", &O::seed, 0, {}, "seed the synthetic scene was made with")
                                 .param_string("folder", &O::folder, "output folder");
  return params;
}

NodeDef make_relight_truth() {
  NodeSchema s("relight.truth", 3, "ground-truth relighting of a synthetic scene (true materials and emitters)");
  s.input("scene", "Scene", "the synthetic scene (mesh and cameras)")
      .output("images", "Tensor", "[N, H, W, 3] linear radiance")
      .output("files", "FileSet", "<folder>/<view>.exr and .png");
  relight_truth_params().declare(relight_params(s));
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    const RelightTruthOptions o = relight_truth_params().fill(ctx);
    synth::SynthRoom room = true_room(*scene, int64_t(o.seed));
    // Roles resolve against the true emitters here (and against the solved ones in
    // relight.render): a graph comparing the two should name objects unless the ranking is clear.
    auto edits = parse_emitter_edits(ctx.params().at("edits"), scene->mesh, room.emitters);
    for (const EmitterEdit& e : edits)
      if (!e.note.empty()) ctx.warn(e.note);
    auto frames = render_relit(*scene, selected_views(ctx, *scene), *room.materials, room.emitters,
                               edits, relight_options(ctx), o.folder, &ctx);
    ctx.output("images", frames.images);
    ctx.output("files", std::make_shared<FileSet>(std::move(frames.files)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_relight_truth);
}  // namespace iif
