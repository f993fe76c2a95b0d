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
// The reference is the `reference` input or, when it is not connected, the file `reference_file`
// (eval/emitters_json.h; the main graph names ${scene}/truth/emitters.json, which our generator
// and the Cycles rooms write). A scene without that file (a real capture) has no truth to compare
// with: the node skips and says so, and the run goes on.
//
// Worst-case metric: emitter_worst_power_factor, max over the reference's emitting objects of
// max(ratio, 1 / ratio) on luminance (a missed object counts as 1e3), the number issue targets
// such as "every emitter within a factor 1.5" are stated in.
//
// Metrics: emitter_power_ratio, emitter_worst_power_factor, emitter_log_power_rmse, emitter_area_recall,
//   emitter_power_precision, emitter_objects_spurious, emitter_objects_missed, and
//   power_ratio_<object name> (luminance) per object emitting in either set.
#include <algorithm>
#include <filesystem>

#include "eval/emitter_accuracy.h"
#include "eval/emitters_json.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/values.h"
#include "scene/load_common.h"

namespace iif {
namespace {

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json triple(const std::array<double, 3>& v) {
  return nlohmann::json::array({finite_or_null(v[0]), finite_or_null(v[1]), finite_or_null(v[2])});
}

struct EmittersEvalOptions {
  std::string reference_file;  // "": the reference is the input
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<EmittersEvalOptions>& emitters_eval_params() {
  static const auto params = ParamBinder<EmittersEvalOptions>().param_string(
      "reference_file", &EmittersEvalOptions::reference_file,
      "without the reference input: a JSON file of reference emitters (a scene's truth/emitters.json); "
      "the node skips when it does not exist");
  return params;
}

NodeDef make_emitters_eval() {
  NodeSchema s("eval.emitters", 2, "solved emitters against reference ones: power ratio per object and channel");
  s.input("scene", "Scene", "the mesh both emitter sets index")
      .input("emitters", "EmitterSet", "the emitters to evaluate (ipt.lighting)")
      .optional_input("reference", "EmitterSet", "the reference (relight.true_emitters, or another solve)")
      .output("metrics", "Json", "scene-wide metrics and an `objects` table (power per channel, ratios)");
  emitters_eval_params().declare(s);
  auto fingerprint = [](const nlohmann::json& params) {
    return scene::fingerprint_files({std::filesystem::path(params.value("reference_file", std::string()))});
  };
  NodeDef def{std::move(s), nullptr, fingerprint};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto solved = ctx.require<ipt::EmitterSet>("emitters");
    auto reference_input = ctx.input_as<ipt::EmitterSet>("reference");
    const std::filesystem::path file = emitters_eval_params().fill(ctx).reference_file;
    if (bool(reference_input) == !file.empty())
      throw NodeError("give the reference either as the `reference` input or as `reference_file`, not both or neither");
    Emitters reference;
    if (reference_input) {
      reference = reference_input->emitters;
    } else if (!std::filesystem::exists(file)) {
      ctx.skip("no reference emitters (" + file.string() + " does not exist): the emitters are not evaluated");
      ctx.output("metrics", std::make_shared<Json>(nlohmann::json::object()));
      return;
    } else {
      try {
        reference = read_emitters_json(file, scene->mesh);
      } catch (const std::invalid_argument& e) {
        throw NodeError(std::string("reference_file: ") + e.what());
      }
    }
    EmitterAccuracy acc;
    try {
      acc = emitter_accuracy(scene->mesh, solved->emitters, reference);
    } catch (const std::invalid_argument& e) {
      throw NodeError(std::string(e.what()) + " (are both emitter sets of this scene?)");
    }
    nlohmann::json m = {{"emitter_power_ratio", finite_or_null(acc.power_ratio)},
                        {"emitter_log_power_rmse", acc.log_power_rmse},
                        {"emitter_area_recall", acc.area_recall},
                        {"emitter_power_precision", acc.power_precision},
                        {"emitter_objects_spurious", double(acc.spurious_objects)},
                        {"emitter_objects_missed", double(acc.missed_objects)}};
    double worst_factor = 1;
    for (const auto& o : acc.objects) {
      const double ref = o.reference_power[0] + o.reference_power[1] + o.reference_power[2];
      if (ref <= 0) continue;  // spurious objects are counted apart (emitter_objects_spurious)
      const double r = o.luminance_ratio();
      worst_factor = std::max(worst_factor, r > 0 ? std::max(r, 1 / r) : 1e3);
    }
    m["emitter_worst_power_factor"] = worst_factor;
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
