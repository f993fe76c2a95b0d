#include "eval/emitters_json.h"

#include <fstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace iif {
namespace {

Vec3f radiance_at(const nlohmann::json& e, const std::string& where) {
  const auto it = e.find("radiance");
  if (it == e.end() || !it->is_array() || it->size() != 3)
    throw std::invalid_argument(where + ".radiance: expected [r, g, b]");
  Vec3f le;
  for (int c = 0; c < 3; ++c) {
    if (!(*it)[c].is_number() || (*it)[c].get<double>() < 0)
      throw std::invalid_argument(where + ".radiance[" + std::to_string(c) + "]: expected a number >= 0");
    le[c] = (*it)[c].get<float>();
  }
  return le;
}

}  // namespace

Emitters read_emitters_json(const std::filesystem::path& path, const Mesh& mesh) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path.string() + ": cannot be read");
  auto doc = nlohmann::json::parse(in, nullptr, false);
  if (doc.is_discarded()) throw std::invalid_argument(path.string() + ": not valid JSON");
  if (!doc.is_object() || !doc.contains("emitters") || !doc["emitters"].is_array())
    throw std::invalid_argument(path.string() + ": $.emitters: expected an array of {triangle, radiance}");
  Emitters out;
  const size_t n_tri = mesh.triangles.size();
  const auto& list = doc["emitters"];
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = path.string() + ": $.emitters[" + std::to_string(i) + "]";
    const auto& e = list[i];
    if (!e.is_object() || !e.contains("triangle") || !e["triangle"].is_number_unsigned())
      throw std::invalid_argument(where + ".triangle: expected a triangle index >= 0");
    const uint64_t t = e["triangle"].get<uint64_t>();
    if (t >= n_tri)
      throw std::invalid_argument(where + ".triangle: " + std::to_string(t) + " is outside the scene's " +
                                  std::to_string(n_tri) + " triangles (is the file of this scene?)");
    out.triangles.push_back(uint32_t(t));
    out.radiance.push_back(radiance_at(e, where));
  }
  return out;
}

}  // namespace iif
