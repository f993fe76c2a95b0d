// fusion.import_candidates — prior sampling import (docs/method.md §2)
// -----------------------------------------------------------------------------------------
// Reads K single-view PBR candidates per view from the published layout
//   <path>/1_single_view_prediction/<version>/{albedo,roughness,metallic}/<view>_<k>.png
// or the same under <path>/train/ (the published IIF pipeline's location)
// (<view> is the view name, e.g. 000_0001; the first K files in sorted order are used),
// resizes them to the view's resolution when needed (bilinear, re-quantised) and keeps them as
// 8 bits per channel: albedo RGB + roughness + metallic = 5 bytes per pixel per candidate.
// Roughness and metallic use channel 0. Memory: views x W x H x K x 5 bytes (docs/evaluation.md).
//
// Parameters: path (scene folder; "" = the folder the scene was loaded from), version ("auto":
// the only version subfolder; several are an error listing them), K (default 16), brackets
// ("skip": an exposure bracket (scene/brackets.h) gets no candidates and its files need not
// exist: a frame 3 or more stops short is too dark for a single-view predictor to read, and the
// fusion weighs what it sees once, through the normal view of the same pose; "read": read them
// like any view's).
// Fingerprint: names, sizes and mtimes of every candidate file, so edits invalidate the cache.
#include "fusion/candidate_import.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "scene/brackets.h"
#include "scene/scene.h"

namespace iif {
namespace {

struct ImportCandidatesOptions {
  std::string path;  // "": the scene's root
  std::string version = "auto";
  int K = 16;
  bool read_brackets = false;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<ImportCandidatesOptions>& import_candidates_params() {
  using O = ImportCandidatesOptions;
  static const auto params =
      ParamBinder<O>()
          .param_string("path", &O::path, "scene folder holding 1_single_view_prediction/ or train/1_single_view_prediction/ (\"\": the scene's root)")
          .param_string("version", &O::version, "version subfolder (\"auto\": the only one; several are an error)")
          .param_int("K", &O::K, 1, 1024, "candidates per view (the first K in sorted order)")
          .param_enum("brackets", &O::read_brackets, {{"skip", false}, {"read", true}},
                      "exposure brackets (views 3 stops or more under the median exposure, scene/brackets.h): "
                      "skip (no candidates; their files need not exist) or read them like any view");
  return params;
}

NodeDef make_import_candidates() {
  NodeSchema s("fusion.import_candidates", 3,
               "K single-view albedo/roughness/metallic candidates per view from "
               "<scene>/[train/]1_single_view_prediction/<version>/, 8-bit");
  s.input("scene", "Scene", "the posed views (names and resolutions)")
      .output("candidates", "Candidates", "K candidates per view, 5 bytes per pixel");
  import_candidates_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    const ImportCandidatesOptions o = import_candidates_params().fill(ctx);
    std::filesystem::path dir = o.path;
    if (dir.empty()) dir = scene->root;
    if (dir.empty()) throw NodeError("parameter 'path' is empty and the scene has no root folder");
    const std::vector<uint8_t> brackets = o.read_brackets ? std::vector<uint8_t>{} : bracket_views(*scene);
    std::vector<CandidateViewSpec> views;
    size_t skipped = 0;
    for (size_t v = 0; v < scene->views.size(); ++v) {
      const View& view = scene->views[v];
      const bool skip = v < brackets.size() && brackets[v];
      skipped += skip;
      views.push_back({view.name, view.camera.width, view.camera.height, skip});
    }
    const int K = o.K;
    std::shared_ptr<Candidates> c;
    try {
      c = import_candidates(dir, o.version, views, K);
    } catch (const NodeError&) {
      throw;
    } catch (const std::exception& e) {
      throw NodeError(e.what());
    }
    size_t bytes = 0;
    for (const auto& v : c->views) bytes += v.data.size();
    ctx.metric("bytes", double(bytes));
    ctx.metric("bracket_views_skipped", double(skipped));
    ctx.info("loaded " + std::to_string(K) + " candidates for " + std::to_string(views.size() - skipped) + " views (" +
             std::to_string(bytes >> 20) + " MiB)" +
             (skipped ? "; none for the " + std::to_string(skipped) + " exposure bracket(s)" : ""));
    ctx.output("candidates", c);
  };
  def.fingerprint = [](const nlohmann::json& p) {
    return candidate_fingerprint(p.at("path").get<std::string>(), p.at("version").get<std::string>());
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_import_candidates);
}  // namespace iif
