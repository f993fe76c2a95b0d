// The order phase of build_graph (graph.cpp): a graph's nodes sorted producers first, the order
// Graph::nodes holds and every later step (keys, planning, execution) relies on. Internal to the
// engine, not installed.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "iif/graph.h"

namespace iif {

// The indices of `nodes` (wired: GraphNode::inputs; `by_id` maps an id to its index), producers
// first (Kahn). Among the ready nodes the smallest file index goes first: a stable order that
// keeps the file's order where it can. Nodes on or behind a cycle follow in file order, and one
// cycle is reported by name ("nodes: cycle: a -> b -> a").
std::vector<size_t> topological_order(const std::vector<GraphNode>& nodes, const std::map<std::string, size_t>& by_id,
                                      std::vector<GraphError>& errors);

}  // namespace iif
