// How the engine's error messages quote a value, list names and print a bound: one definition
// each, so that every message of graph loading (graph.cpp, graph_include.cpp, graph_params.cpp,
// substitute.cpp, ...) reads alike. Internal to the engine, not installed.
#pragma once
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace iif {

// A JSON value as an error message quotes it: dumped, cut to 80 characters.
inline std::string show(const nlohmann::json& j) {
  std::string s = j.dump();
  return s.size() > 80 ? s.substr(0, 77) + "..." : s;
}

// Names listed in a message, "a, b, c"; "none" for an empty list, so that "(inputs: none)"
// says there is nothing to choose rather than ending in an empty parenthesis.
inline std::string join(const std::vector<std::string>& names, const char* separator = ", ") {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) s += (i ? separator : "") + names[i];
  return s.empty() ? "none" : s;
}

// The keys of a JSON object, in its order, to list in a message (empty for anything else).
inline std::vector<std::string> keys_of(const nlohmann::json& obj) {
  std::vector<std::string> k;
  if (obj.is_object())
    for (auto it = obj.begin(); it != obj.end(); ++it) k.push_back(it.key());
  return k;
}

// A parameter bound as a message prints it: whole numbers without a fraction or exponent
// ("[0, 1000000]", not "[0, 1e+06]"), other numbers as a stream prints them.
inline std::string format_bound(double v) {
  if (std::isfinite(v) && std::floor(v) == v && std::fabs(v) < 1e15) return std::to_string(static_cast<int64_t>(v));
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace iif
