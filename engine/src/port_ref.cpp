#include "port_ref.h"

#include "error_text.h"

namespace iif {

std::optional<PortRef> parse_ref(const nlohmann::json& v, const std::string& path, std::vector<GraphError>& errors) {
  if (v.is_string()) {
    auto s = v.get<std::string>();
    auto dot = s.find('.');
    if (dot != std::string::npos && dot > 0 && dot + 1 < s.size()) return PortRef{s.substr(0, dot), s.substr(dot + 1)};
  }
  errors.push_back({path, "expected \"node.port\", got " + show(v)});
  return std::nullopt;
}

bool types_match(const std::string& produced, const std::string& expected) {
  return produced == expected || produced == "Any" || expected == "Any";
}

}  // namespace iif
