// Checking a node's parameters against its schema (iif/node.h, ParamSpec): the rules a graph's
// nodes (graph.cpp, resolve_node_params) and validate_params (iif/graph.h) share, so that a
// parameter is accepted, canonicalised and reported alike in both. Internal to the engine, not
// installed.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "iif/graph.h"
#include "iif/node.h"

namespace iif {

// What a parameter takes, as a message names it: "integer in [1, 64]", "one of \"a\", \"b\"".
std::string param_type_text(const ParamSpec& p);

// "expected " + param_type_text: how a rejected value's message begins.
std::string expected_text(const ParamSpec& p);

// The canonical value of parameter `p` given as `v` (after ${var} substitution; `raw` is the value
// as written, before it), or nullopt after recording an error at `path` when `v` does not fit.
// Canonical: an Int as an integer, a Float as a double (so that 1 and 1.0 are one cache key).
std::optional<nlohmann::json> check_param(const ParamSpec& p, nlohmann::json v, const nlohmann::json& raw,
                                          const std::string& path, std::vector<GraphError>& errors);

// Whether a node must be given `p`: it has no default, and is not a JSON parameter (which may
// legitimately default to null).
bool is_required(const ParamSpec& p);

// The canonical value of `p` when it is not given (a Float's default as a double, like
// check_param; null for a JSON parameter without a default). Only for a `p` not is_required.
nlohmann::json canonical_default(const ParamSpec& p);

}  // namespace iif
