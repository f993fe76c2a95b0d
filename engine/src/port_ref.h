// Wires between nodes: a "node.port" reference as a graph writes it, and which port types may be
// connected. Used by graph.cpp's wire phase. Internal to the engine, not installed.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "iif/graph.h"

namespace iif {

// The reference a wire `v` names ("fit.materials"), or nullopt after recording an error at `path`
// when `v` is not a string "node.port" with both parts non-empty.
std::optional<PortRef> parse_ref(const nlohmann::json& v, const std::string& path, std::vector<GraphError>& errors);

// Whether an output of type `produced` may feed an input of type `expected`: the same type, or
// "Any" at either end (a generic node, checked when it runs).
bool types_match(const std::string& produced, const std::string& expected);

}  // namespace iif
