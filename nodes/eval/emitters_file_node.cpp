// eval.emitters_file — emitters read from a JSON file, as the EmitterSet the lighting solve makes
// -----------------------------------------------------------------------------------------
// Reads the `emitters` array of a file (eval/emitters_json.h): an earlier run's
// reconstruction.json (export.json; docs/export.md), or a scene's truth/emitters.json (written by
// `iif scene make` and by the Cycles rooms of bench/cycles/; docs/file-formats.md), so a user can
// relight, re-render or compare with lights known from elsewhere. A missing file, a malformed
// entry (named by its JSON path) or a triangle outside the scene's mesh is an error naming the
// file. Fingerprint: the file's name, size and mtime.
#include <filesystem>

#include "eval/emitters_json.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "ipt/values.h"
#include "scene/load_common.h"

namespace iif {
namespace {
namespace fs = std::filesystem;

struct EmittersFileOptions {
  std::string path;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<EmittersFileOptions>& emitters_file_params() {
  static const auto params = ParamBinder<EmittersFileOptions>().param_string(
      "path", &EmittersFileOptions::path, "the JSON file with an `emitters` array of {triangle, radiance}");
  return params;
}

NodeDef make_emitters_file() {
  NodeSchema s("eval.emitters_file", 1, "emitters read from a JSON file (a reconstruction.json, or a scene's truth/emitters.json)");
  s.input("scene", "Scene", "the mesh the triangle ids index")
      .output("emitters", "EmitterSet", "the file's emitting triangles and their radiance");
  emitters_file_params().declare(s);
  auto fingerprint = [](const nlohmann::json& params) {
    return scene::fingerprint_files({fs::path(params.value("path", std::string()))});
  };
  NodeDef def{std::move(s), nullptr, fingerprint};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    const fs::path path = emitters_file_params().fill(ctx).path;
    if (path.empty()) throw NodeError("path: expected a JSON file with an `emitters` array");
    auto out = std::make_shared<ipt::EmitterSet>();
    try {
      out->emitters = read_emitters_json(path, scene->mesh);
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
    ctx.metric("emitters", double(out->emitters.triangles.size()));
    ctx.output("emitters", out);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_emitters_file);
}  // namespace iif
