// Overrides (iif/graph.h): `--set key=value`, node-id patterns ("*lighting.spp") and set files.
// Here they are only read and checked on their own; graph.cpp applies them to a graph (its
// override phase), where an unknown node or variable is reported.
#include <algorithm>

#include "error_text.h"
#include "iif/graph.h"
#include "substitute.h"

namespace iif {

using nlohmann::json;

Override Override::parse(std::string_view kv) {
  auto eq = kv.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw std::invalid_argument("expected key=value, got '" + std::string(kv) + "'");
  Override o;
  o.key = std::string(kv.substr(0, eq));
  std::string text(kv.substr(eq + 1));
  json parsed = json::parse(text, nullptr, /*allow_exceptions=*/false);
  o.value = parsed.is_discarded() ? json(text) : parsed;
  return o;
}

bool is_pattern_key(std::string_view key) {
  auto dot = key.find('.');
  return dot != std::string_view::npos && key.substr(0, dot).find('*') != std::string_view::npos;
}

bool glob_match(std::string_view pattern, std::string_view text) {
  // Greedy with one backtrack point (the last '*'): linear enough for node ids.
  size_t p = 0, t = 0, star = std::string_view::npos, resume = 0;
  while (t < text.size()) {
    if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      resume = t;
    } else if (p < pattern.size() && pattern[p] == text[t]) {
      ++p, ++t;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      t = ++resume;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

std::vector<Override> set_file_overrides(const json& doc, const std::filesystem::path& file) {
  const std::string name = "set file " + file.string();
  if (!doc.is_object())
    throw std::runtime_error(name + ": expected a JSON object of overrides {\"node.param\": value, \"variable\": value}, got " +
                             show(doc));
  const std::string dir = std::filesystem::absolute(file).parent_path().lexically_normal().string();
  std::vector<Override> out;
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    if (it.key() == "doc") {
      if (!it.value().is_string()) throw std::runtime_error(name + ": \"doc\": expected a string, got " + show(it.value()));
      continue;
    }
    if (it.key().empty() || it.key().front() == '.' || it.key().back() == '.')
      throw std::runtime_error(name + ": key '" + it.key() + "': expected \"node.param\" or \"variable\"");
    out.push_back({it.key(), replace_in_strings(it.value(), "${set_dir}", dir), name});
  }
  // An object has no order: patterns first, so that an exact key of the same file wins.
  std::stable_partition(out.begin(), out.end(), [](const Override& o) { return is_pattern_key(o.key); });
  return out;
}

std::vector<Override> read_set_file(const std::filesystem::path& file) {
  json doc;
  try {
    doc = read_json_file(file);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("set file ") + e.what());
  }
  return set_file_overrides(doc, file);
}

}  // namespace iif
