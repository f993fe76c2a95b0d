// A scene batch: one graph over many scene folders (the benchmark family's rooms), expressed as
// a sweep whose variants are the scenes (variant k sets `scene` to folder k), so that a batch is
// run, submitted to Slurm, re-submitted and collected exactly like a sweep (`iif batch`, which
// writes the sweep file and hands it to `iif sweep`).
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace iif::cli {

// Scene folders listed in FILE: one a line, relative to FILE's folder unless absolute; blank
// lines and lines starting with '#' are ignored. Throws std::runtime_error naming the file and
// line of a folder that does not exist.
std::vector<std::filesystem::path> read_scene_list(const std::filesystem::path& file);

// The sweep document: {"doc", "base": GRAPH (absolute), "variants": [{"name", "set": {"scene":
// folder}}...]}. A variant is named after its folder (the folder's name, or its whole path when
// two folders share a name). Throws std::invalid_argument for no scenes, a folder given twice or
// a folder that does not exist.
nlohmann::json scene_batch_sweep(const std::filesystem::path& graph, const std::vector<std::filesystem::path>& scenes);

}  // namespace iif::cli
