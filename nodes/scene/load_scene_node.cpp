// scene.load — a scene folder in any layout we read, recognised by its camera files
// -----------------------------------------------------------------------------------------
// The loader graphs/iif.json uses, so one graph serves FIPT/IIF, nerfstudio/ScanNet++ and COLMAP
// folders. `layout` "auto" picks the layout whose camera file is present (train/transforms.json:
// fipt; transforms.json, nerfstudio/ or dslr/nerfstudio/transforms.json: nerfstudio; sparse/0/ or
// sparse/ with cameras.bin|txt: colmap) and refuses a folder holding several (scene_layout.h);
// naming the layout skips the recognition. Then it runs exactly what scene.load_fipt,
// scene.load_nerfstudio or scene.load_colmap run, with their parameters; a parameter set to
// other than its default that the chosen layout does not read is an error naming it, so that a
// setting is never silently ignored.
//
// Parameters: layout ("auto", "fipt", "nerfstudio", "colmap"), and the union of the three
// loaders' parameters (docs/nodes.md, scene.load_*):
//   all:                path, object_from, nan_policy, max_views, scale_down, index_offset, load_truth
//   fipt:               images
//   nerfstudio:         transforms, segmentation
//   nerfstudio, colmap: images_dir, mesh, face_property
//   colmap:             sparse, unlabeled_objects
// Metrics: those of the loaders; the log names the layout loaded.
#include "iif/registry.h"
#include "scene/load_node_common.h"
#include "scene/scene_layout.h"

namespace iif {
namespace {

struct LayoutParam {
  const char* name;
  std::vector<scene::SceneLayout> layouts;
};

const std::vector<LayoutParam>& layout_params() {
  using L = scene::SceneLayout;
  static const std::vector<LayoutParam> table = {
      {"images", {L::Fipt}},
      {"transforms", {L::Nerfstudio}},
      {"segmentation", {L::Nerfstudio}},
      {"images_dir", {L::Nerfstudio, L::Colmap}},
      {"mesh", {L::Nerfstudio, L::Colmap}},
      {"face_property", {L::Nerfstudio, L::Colmap}},
      {"sparse", {L::Colmap}},
      {"unlabeled_objects", {L::Colmap}},
  };
  return table;
}

// Throws when a parameter the layout does not read differs from its default.
void check_params_apply(const NodeSchema& s, const nlohmann::json& params, scene::SceneLayout layout) {
  for (const auto& lp : layout_params()) {
    bool applies = false;
    for (auto l : lp.layouts) applies = applies || l == layout;
    if (applies || !params.contains(lp.name)) continue;
    for (const auto& p : s.params)
      if (p.name == lp.name && params.at(lp.name) != p.default_value) {
        std::string where;
        for (auto l : lp.layouts) where += (where.empty() ? "" : ", ") + std::string(scene::layout_name(l));
        throw NodeError("parameter '" + std::string(lp.name) + "' = " + params.at(lp.name).dump() +
                        " applies to the " + where + " layout only, but the scene is loaded as " +
                        scene::layout_name(layout));
      }
  }
}

scene::SceneLayout layout_of(const nlohmann::json& params, const scene::LoadOptions& opt) {
  const std::string name = params.at("layout").get<std::string>();
  if (name != "auto") return *scene::layout_from_name(name);  // the enum admits only known names
  return scene::detect_layout(params.at("path").get<std::string>(), opt);
}

NodeDef make_load_scene_node() {
  NodeSchema s("scene.load", 2,
               "a scene folder in the FIPT/IIF, nerfstudio or COLMAP layout, recognised by its camera files or named");
  s.output("scene", "Scene", "mesh with object ids, posed views, images, optional ground truth");
  scene::add_common_load_params(s)
      .param_enum("layout", "auto", {"auto", "fipt", "nerfstudio", "colmap"},
                  "folder layout; auto: the one whose camera file is present (several: an error)")
      .param_enum("images", "auto", {"auto", "hdr", "ldr"}, "fipt: input images .exr (HDR) or .png (LDR); auto prefers .exr")
      .param_string("transforms", "", "nerfstudio: transforms.json relative to path (empty: search the usual places)")
      .param_string("segmentation", "", "nerfstudio: folder of per-view object id maps <image stem>.png|.exr (empty: none)");
  scene::add_colmap_load_params(s, /*any_layout=*/true);
  scene::add_exposure_param(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    scene::SceneLayout layout;
    try {
      layout = layout_of(ctx.params(), scene::options_from_params(ctx.params()));
    } catch (const scene::LoadError& e) {
      throw NodeError(e.what());
    }
    check_params_apply(ctx.schema(), ctx.params(), layout);
    ctx.info(std::string("layout ") + scene::layout_name(layout));
    scene::run_loader(ctx, [layout](const auto& root, const auto& opt, auto& report, const auto& progress) {
      return scene::load_scene(root, layout, opt, report, progress);
    });
  };
  def.fingerprint = [](const nlohmann::json& params) {
    const std::filesystem::path root = params.at("path").get<std::string>();
    const scene::LoadOptions opt = scene::options_from_params(params);
    std::vector<std::filesystem::path> files;
    try {
      files = scene::scene_input_files(root, layout_of(params, opt), opt);
    } catch (const std::exception&) {
      // No layout recognised (the run will say why): hash what recognition looks at, so the
      // entry changes once the folder is completed.
      for (const char* f : {"train/transforms.json", "transforms.json", "nerfstudio/transforms.json",
                            "dslr/nerfstudio/transforms.json", "sparse/0/cameras.bin", "sparse/0/cameras.txt",
                            "sparse/cameras.bin", "sparse/cameras.txt"})
        files.push_back(root / f);
    }
    return scene::fingerprint_files(files);
  };
  def.cache = CachePolicy::Memory;
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_load_scene_node);
}  // namespace iif
