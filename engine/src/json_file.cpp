// read_json_file (iif/graph.h): graphs, sweep files, set files and included graphs are read here,
// so that a missing or broken file is reported alike for each.
#include <fstream>
#include <sstream>

#include "iif/graph.h"

namespace iif {

nlohmann::json read_json_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(file.string() + ": invalid JSON: " + e.what());
  }
}

}  // namespace iif
