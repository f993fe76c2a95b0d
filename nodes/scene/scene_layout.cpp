#include "scene/scene_layout.h"

#include "scene/colmap_loader.h"
#include "scene/colmap_model.h"
#include "scene/fipt_loader.h"
#include "scene/nerfstudio_loader.h"

namespace fs = std::filesystem;

namespace iif::scene {

const char* layout_name(SceneLayout l) {
  switch (l) {
    case SceneLayout::Fipt: return "fipt";
    case SceneLayout::Nerfstudio: return "nerfstudio";
    case SceneLayout::Colmap: return "colmap";
  }
  return "unknown";
}

std::optional<SceneLayout> layout_from_name(const std::string& name) {
  for (SceneLayout l : {SceneLayout::Fipt, SceneLayout::Nerfstudio, SceneLayout::Colmap})
    if (name == layout_name(l)) return l;
  return std::nullopt;
}

std::vector<LayoutEvidence> layouts_present(const fs::path& root, const LoadOptions& opt) {
  std::vector<LayoutEvidence> found;
  std::error_code ec;
  if (fs::is_regular_file(root / "train" / "transforms.json", ec))
    found.push_back({SceneLayout::Fipt, root / "train" / "transforms.json"});
  fs::path tf = nerfstudio_transforms_path(root, opt);
  if (!tf.empty() && fs::is_regular_file(tf, ec)) found.push_back({SceneLayout::Nerfstudio, tf});
  fs::path model = colmap_model_dir(root, opt);
  if (!model.empty())
    for (const char* f : {"cameras.bin", "cameras.txt"})
      if (fs::is_regular_file(model / f, ec)) {
        found.push_back({SceneLayout::Colmap, model / f});
        break;
      }
  return found;
}

SceneLayout detect_layout(const fs::path& root, const LoadOptions& opt) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) fail(root, "scene folder not found");
  auto found = layouts_present(root, opt);
  if (found.size() == 1) return found[0].layout;
  if (found.empty())
    fail(root, "no scene layout recognised: expected train/transforms.json (FIPT/IIF), transforms.json, "
               "nerfstudio/transforms.json or dslr/nerfstudio/transforms.json (nerfstudio), or "
               "sparse/0/ or sparse/ with cameras.bin|txt (COLMAP)");
  std::string list;
  for (const auto& e : found)
    list += (list.empty() ? "" : ", ") + std::string(layout_name(e.layout)) + " (" + e.file.string() + ")";
  fail(root, "holds the camera files of several layouts: " + list +
                 "; name the one to load with the 'layout' parameter (--set scene.layout=NAME)");
}

std::shared_ptr<Scene> load_scene(const fs::path& root, SceneLayout layout, const LoadOptions& opt,
                                  LoadReport& report, const ProgressFn& progress) {
  switch (layout) {
    case SceneLayout::Fipt: return load_fipt(root, opt, report, progress);
    case SceneLayout::Nerfstudio: return load_nerfstudio(root, opt, report, progress);
    case SceneLayout::Colmap: return load_colmap(root, opt, report, progress);
  }
  fail(root, "unknown layout");
}

std::vector<fs::path> scene_input_files(const fs::path& root, SceneLayout layout, const LoadOptions& opt) {
  switch (layout) {
    case SceneLayout::Fipt: return fipt_input_files(root);
    case SceneLayout::Nerfstudio: return nerfstudio_input_files(root, opt);
    case SceneLayout::Colmap: return colmap_input_files(root, opt);
  }
  return {};
}

}  // namespace iif::scene
