#include "substitute.h"
#include "error_text.h"

namespace iif {
namespace {

using json = nlohmann::json;

json substitute_string(const std::string& s, const std::string& path, const VariableLookup& lookup,
                       std::vector<GraphError>& errors) {
  if (s.find("${") == std::string::npos) return s;
  if (is_whole_reference(s)) {
    const json* val = lookup(s.substr(2, s.size() - 3), path);
    return val ? *val : json(s);
  }
  std::string out;
  size_t i = 0;
  while (i < s.size()) {
    size_t open = s.find("${", i);
    if (open == std::string::npos) {
      out += s.substr(i);
      break;
    }
    size_t close = s.find('}', open);
    if (close == std::string::npos) {
      errors.push_back({path, "unterminated '${' in " + show(s)});
      return s;
    }
    out += s.substr(i, open - i);
    if (const json* val = lookup(s.substr(open + 2, close - open - 2), path))
      out += val->is_string() ? val->get<std::string>() : val->dump();
    i = close + 1;
  }
  return out;
}

}  // namespace

bool is_whole_reference(const std::string& s) {
  return s.size() > 3 && s.rfind("${", 0) == 0 && s.back() == '}' && s.find('}') == s.size() - 1;
}

json substitute_variables(const json& v, const std::string& path, const VariableLookup& lookup,
                          std::vector<GraphError>& errors) {
  if (v.is_string()) return substitute_string(v.get<std::string>(), path, lookup, errors);
  if (v.is_array()) {
    json out = json::array();
    for (size_t i = 0; i < v.size(); ++i)
      out.push_back(substitute_variables(v[i], path + "[" + std::to_string(i) + "]", lookup, errors));
    return out;
  }
  if (v.is_object()) {
    json out = json::object();
    for (auto it = v.begin(); it != v.end(); ++it)
      out[it.key()] = substitute_variables(it.value(), path + "." + it.key(), lookup, errors);
    return out;
  }
  return v;
}

json replace_in_strings(const json& v, const std::string& token, const std::string& text) {
  if (v.is_string()) {
    std::string s = v.get<std::string>();
    for (size_t p = 0; (p = s.find(token, p)) != std::string::npos; p += text.size()) s.replace(p, token.size(), text);
    return s;
  }
  if (v.is_array() || v.is_object()) {
    json out = v;
    for (auto it = out.begin(); it != out.end(); ++it) *it = replace_in_strings(*it, token, text);
    return out;
  }
  return v;
}

}  // namespace iif
