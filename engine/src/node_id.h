// What a node id may hold, the one rule graph.cpp (a graph's node ids) and graph_include.cpp
// (an included graph's ids and its prefix) check. Internal to the engine, not installed.
#pragma once
#include <algorithm>
#include <cctype>
#include <string>

namespace iif {

// Letters, digits, '_' and '-' only; true for the empty string (an include's prefix may be "").
inline bool has_only_id_chars(const std::string& s) {
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; });
}

// A node id: not empty, and only the characters above (ids are joined with '.' into output
// references and with a prefix into expanded ids, so neither '.' nor spaces may appear).
inline bool is_valid_node_id(const std::string& id) { return !id.empty() && has_only_id_chars(id); }

}  // namespace iif
