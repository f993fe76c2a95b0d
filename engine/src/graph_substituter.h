// A graph's own ${var} substitution (substitute.h has the rule) against its variables
// (Graph::vars), recording which variables were referenced: a `--set var=...` that names neither
// a declared nor a referenced variable is a typo (graph.cpp, check_variable_overrides). Internal
// to the engine, not installed.
#pragma once
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "iif/graph.h"

namespace iif {

class GraphSubstituter {
 public:
  // `vars` and `errors` must outlive the substituter; errors (unknown variable, variable without
  // a value) are appended to `errors` with the JSON path where the ${var} is written.
  GraphSubstituter(const nlohmann::json& vars, std::vector<GraphError>& errors) : vars_(vars), errors_(errors) {}

  // `v` (at JSON path `path`) with every ${var} replaced.
  nlohmann::json apply(const nlohmann::json& v, const std::string& path);
  // Every variable name applied so far, known or not.
  const std::set<std::string>& referenced() const { return referenced_; }

 private:
  const nlohmann::json* lookup(const std::string& name, const std::string& path);

  const nlohmann::json& vars_;
  std::vector<GraphError>& errors_;
  std::set<std::string> referenced_;
};

}  // namespace iif
