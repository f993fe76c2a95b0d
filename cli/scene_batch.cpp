// Scene batches as sweeps (see scene_batch.h).
#include "scene_batch.h"

#include <fstream>
#include <map>
#include <set>
#include <stdexcept>

namespace iif::cli {
namespace fs = std::filesystem;

namespace {
fs::path normal_dir(const fs::path& p) {
  fs::path n = fs::absolute(p).lexically_normal();
  if (n.filename().empty()) n = n.parent_path();  // "rooms/studio/" -> "rooms/studio"
  return n;
}
}  // namespace

std::vector<fs::path> read_scene_list(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot read the scene list");
  std::vector<fs::path> scenes;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto last = line.find_last_not_of(" \t\r");
    fs::path p = line.substr(first, last - first + 1);
    if (p.is_relative()) p = fs::absolute(file).parent_path() / p;
    std::error_code ec;
    if (!fs::is_directory(p, ec))
      throw std::runtime_error(file.string() + ":" + std::to_string(number) + ": '" + p.string() + "' is not a folder");
    scenes.push_back(normal_dir(p));
  }
  return scenes;
}

nlohmann::json scene_batch_sweep(const fs::path& graph, const std::vector<fs::path>& scenes) {
  if (scenes.empty()) throw std::invalid_argument("no scene folders (give them as arguments or with --scenes FILE)");
  std::vector<fs::path> dirs;
  std::set<fs::path> seen;
  std::map<std::string, int> name_count;
  for (const auto& s : scenes) {
    std::error_code ec;
    if (!fs::is_directory(s, ec)) throw std::invalid_argument("scene '" + s.string() + "' is not a folder");
    fs::path d = normal_dir(s);
    if (!seen.insert(d).second) throw std::invalid_argument("scene '" + d.string() + "' is given twice");
    ++name_count[d.filename().string()];
    dirs.push_back(d);
  }
  nlohmann::json variants = nlohmann::json::array();
  for (const auto& d : dirs) {
    const std::string name = name_count[d.filename().string()] == 1 ? d.filename().string() : d.string();
    variants.push_back({{"name", name}, {"set", {{"scene", d.string()}}}});
  }
  return {{"doc", "iif batch: " + graph.filename().string() + " over " + std::to_string(dirs.size()) +
                      " scene(s); written by `iif batch`, one variant per scene"},
          {"base", fs::absolute(graph).lexically_normal().string()},
          {"variants", variants}};
}

}  // namespace iif::cli
