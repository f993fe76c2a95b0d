// relight.true_emitters — the synthetic generator's true emitters, an oracle for ablations
// -----------------------------------------------------------------------------------------
// Rebuilds the synthetic room of `seed` (relight/true_room.h: checked against the scene's mesh)
// and outputs its emitting triangles and radiance as the EmitterSet the lighting solve would
// produce, so that it can stand in for `ipt.lighting` (the transport cache, the fit, the
// evaluation and the relighting take it unchanged) and show what the lighting solve costs
// (graphs/ablations/rerender_limits.sweep.json). Only for scenes made by synth.make_scene /
// `iif scene make` with that seed.
//
// Parameters
//   seed  the seed the synthetic scene was made with (0, the demo's)
// Metrics: emitters (emitting triangles).
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "ipt/values.h"
#include "relight/true_room.h"

namespace iif {
namespace {

// The seed is unsigned, as synth.make_scene's is (an int64_t field would refuse the seeds above
// 2^63 that make_scene accepts).
struct TrueEmittersOptions {
  uint64_t seed = 0;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<TrueEmittersOptions>& true_emitters_params() {
  static const auto params = ParamBinder<TrueEmittersOptions>().param_int(
      "seed", &TrueEmittersOptions::seed, 0, {}, "seed the synthetic scene was made with");
  return params;
}

NodeDef make_true_emitters() {
  NodeSchema s("relight.true_emitters", 1, "oracle: the synthetic generator's true emitters (scenes made by synth.make_scene)");
  s.input("scene", "Scene", "the synthetic scene (its mesh is checked against the seed's room)")
      .output("emitters", "EmitterSet", "the true emitting triangles and their radiance");
  true_emitters_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    synth::SynthRoom room = true_room(*scene, int64_t(true_emitters_params().fill(ctx).seed));
    ctx.metric("emitters", double(room.emitters.triangles.size()));
    auto out = std::make_shared<ipt::EmitterSet>();
    out->emitters = std::move(room.emitters);
    ctx.output("emitters", out);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_true_emitters);
}  // namespace iif
