#include "graph_substituter.h"

#include "error_text.h"
#include "substitute.h"

namespace iif {

using nlohmann::json;

json GraphSubstituter::apply(const json& v, const std::string& path) {
  return substitute_variables(v, path, [this](const std::string& name, const std::string& p) { return lookup(name, p); },
                              errors_);
}

const json* GraphSubstituter::lookup(const std::string& name, const std::string& path) {
  referenced_.insert(name);
  auto it = vars_.find(name);
  if (it == vars_.end()) {
    errors_.push_back({path, "unknown variable '${" + name + "}' (variables: " + join(keys_of(vars_)) + ")"});
    return nullptr;
  }
  if (it->is_null()) {
    errors_.push_back({path, "variable '${" + name + "}' has no value; give it one with --set " + name + "=VALUE"});
    return nullptr;
  }
  return &*it;
}

}  // namespace iif
