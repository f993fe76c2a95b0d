// ${name} substitution in a JSON value: the one rule of graph variables (docs/graph-format.md),
// used by a graph's own variables (graph_substituter.h) and by an included graph's
// (graph_include.cpp). A whole-string "${x}" becomes x's value, so "epochs": "${epochs}" stays a
// number; inside a longer string the value is spliced in as text. Also the folder tokens of set
// and sweep files (replace_in_strings). Internal to the engine, not installed.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "iif/graph.h"

namespace iif {

// Whether s is one reference and nothing else ("${x}"): such a string becomes x's value itself.
bool is_whole_reference(const std::string& s);

// The value of a variable at a JSON path, or nullptr after recording in the caller's errors why
// there is none (unknown, or no value given); a failed whole-string reference is kept as written.
using VariableLookup = std::function<const nlohmann::json*(const std::string& name, const std::string& path)>;

// v with every ${...} replaced; path is v's JSON path (errors name it, arrays and objects extend
// it); an unterminated "${" is recorded in errors and its string kept.
nlohmann::json substitute_variables(const nlohmann::json& v, const std::string& path, const VariableLookup& lookup,
                                    std::vector<GraphError>& errors);

// v with every `token` (a file's folder variable, "${set_dir}" or "${sweep_dir}") in its strings
// replaced by `text`, in arrays and objects too. Set and sweep files replace theirs before the
// graph's own ${var} substitution, which would otherwise call the token an unknown variable.
nlohmann::json replace_in_strings(const nlohmann::json& v, const std::string& token, const std::string& text);

}  // namespace iif
