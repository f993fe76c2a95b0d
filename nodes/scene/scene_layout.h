// One loader for every scene layout we read: FIPT / IIF (train/transforms.json), nerfstudio /
// ScanNet++ (transforms.json) and COLMAP (sparse/0/ or sparse/ with cameras.bin|txt). The
// layout is recognised by the file that defines its cameras, or named; graphs/iif.json loads
// its scene through this (node scene.load), so the pipeline is written once for all layouts.
//
// Recognition does not guess: a folder holding the camera files of several layouts (say a FIPT
// scene someone also ran COLMAP on) is an error listing what was found, to be settled with the
// `layout` parameter (--set scene.layout=colmap).
#pragma once
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "scene/load_common.h"

namespace iif::scene {

enum class SceneLayout { Fipt, Nerfstudio, Colmap };

const char* layout_name(SceneLayout l);  // "fipt", "nerfstudio", "colmap"
std::optional<SceneLayout> layout_from_name(const std::string& name);

// The layouts whose camera file is present under `root` (each with the file that says so),
// in the order fipt, nerfstudio, colmap. Never throws.
struct LayoutEvidence {
  SceneLayout layout;
  std::filesystem::path file;
};
std::vector<LayoutEvidence> layouts_present(const std::filesystem::path& root, const LoadOptions& options);

// The one layout present; throws LoadError naming `root` when none or several are.
SceneLayout detect_layout(const std::filesystem::path& root, const LoadOptions& options);

std::shared_ptr<Scene> load_scene(const std::filesystem::path& root, SceneLayout layout, const LoadOptions& options,
                                  LoadReport& report, const ProgressFn& progress = {});

// Every file the layout's loader may read (for fingerprints); never throws.
std::vector<std::filesystem::path> scene_input_files(const std::filesystem::path& root, SceneLayout layout,
                                                     const LoadOptions& options);

}  // namespace iif::scene
