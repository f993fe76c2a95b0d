// eval.emitters — solved emitters against reference ones, per emitting object
// -----------------------------------------------------------------------------------------
// Compares an EmitterSet (ipt.lighting's) with a reference (relight.true_emitters' truth, or a
// second solve) on the scene's mesh: per object, the solved / reference power per channel, and
// over the scene the total power ratio, the RMS log power error, the emitting area recovered
// and the share of solved power on true emitter triangles (eval/emitter_accuracy.h has the
// definitions). The emission maps' view of the same error is eval.render_metrics' emission_*;
// this node says which light is too bright or too dim, and by how much in each channel —
// what an investigation of the lighting solve needs (docs/inverse-rendering.md).
//
// Metrics: emitter_power_ratio, emitter_log_power_rmse, emitter_area_recall,
//   emitter_power_precision, emitter_objects_spurious, emitter_objects_missed, and
//   power_ratio_<object name> (luminance) per object emitting in either set.
#include "eval/emitter_accuracy.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/values.h"

namespace iif {
namespace {

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json triple(const std::array<double, 3>& v) {
  return nlohmann::json::array({finite_or_null(v[0]), finite_or_null(v[1]), finite_or_null(v[2])});
}

NodeDef make_emitters_eval() {
  NodeSchema s("eval.emitters", 1, "solved emitters against reference ones: power ratio per object and channel");
  s.input("scene", "Scene", "the mesh both emitter sets index")
      .input("emitters", "EmitterSet", "the emitters to evaluate (ipt.lighting)")
      .input("reference", "EmitterSet", "the reference (relight.true_emitters, or another solve)")
      .output("metrics", "Json", "scene-wide metrics and an `objects` table (power per channel, ratios)");
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto solved = ctx.require<ipt::EmitterSet>("emitters");
    auto reference = ctx.require<ipt::EmitterSet>("reference");
    EmitterAccuracy acc;
    try {
      acc = emitter_accuracy(scene->mesh, solved->emitters, reference->emitters);
    } catch (const std::invalid_argument& e) {
      throw NodeError(std::string(e.what()) + " (are both emitter sets of this scene?)");
    }
    nlohmann::json m = {{"emitter_power_ratio", finite_or_null(acc.power_ratio)},
                        {"emitter_log_power_rmse", acc.log_power_rmse},
                        {"emitter_area_recall", acc.area_recall},
                        {"emitter_power_precision", acc.power_precision},
                        {"emitter_objects_spurious", double(acc.spurious_objects)},
                        {"emitter_objects_missed", double(acc.missed_objects)}};
    nlohmann::json objects = nlohmann::json::array();
    for (const auto& o : acc.objects) {
      objects.push_back({{"object", o.object},
                         {"name", o.name},
                         {"solved_power", triple(o.solved_power)},
                         {"reference_power", triple(o.reference_power)},
                         {"power_ratio", triple(o.power_ratio())},
                         {"luminance_ratio", finite_or_null(o.luminance_ratio())}});
      if (std::isfinite(o.luminance_ratio())) ctx.metric("power_ratio_" + o.name, o.luminance_ratio());
    }
    for (auto it = m.begin(); it != m.end(); ++it)
      if (it.value().is_number()) ctx.metric(it.key(), it.value().get<double>());
    m["objects"] = std::move(objects);
    ctx.output("metrics", std::make_shared<Json>(std::move(m)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_emitters_eval);
}  // namespace iif
