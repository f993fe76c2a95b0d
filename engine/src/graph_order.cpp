// The order phase of build_graph: Kahn's sort and, when it stalls, the cycle that stopped it.
#include "graph_order.h"

#include <algorithm>
#include <set>

#include "error_text.h"

namespace iif {
namespace {

// One cycle among the nodes not `done` by the topological sort, "a -> b -> a" in
// producer -> consumer reading order. Walks producer links from the first such node until one
// repeats: that loop is a cycle.
std::string describe_cycle(const std::vector<GraphNode>& nodes, const std::map<std::string, size_t>& by_id,
                           const std::vector<bool>& done) {
  const size_t n = nodes.size();
  size_t start = 0;
  while (done[start]) ++start;
  std::vector<size_t> walk;
  std::vector<int> pos(n, -1);
  size_t cur = start;
  while (pos[cur] < 0) {
    pos[cur] = static_cast<int>(walk.size());
    walk.push_back(cur);
    size_t next = cur;
    for (const auto& [port, ref] : nodes[cur].inputs)
      if (auto it = by_id.find(ref.node); it != by_id.end() && !done[it->second]) {
        next = it->second;
        break;
      }
    cur = next;
  }
  std::vector<std::string> names;
  for (size_t k = static_cast<size_t>(pos[cur]); k < walk.size(); ++k) names.push_back(nodes[walk[k]].id);
  std::reverse(names.begin(), names.end());
  names.push_back(names.front());
  return join(names, " -> ");
}

}  // namespace

std::vector<size_t> topological_order(const std::vector<GraphNode>& nodes, const std::map<std::string, size_t>& by_id,
                                      std::vector<GraphError>& errors) {
  const size_t n = nodes.size();
  std::vector<std::vector<size_t>> consumers(n);
  std::vector<size_t> indegree(n, 0);
  for (size_t i = 0; i < n; ++i) {
    std::set<size_t> producers;
    for (const auto& [port, ref] : nodes[i].inputs)
      if (auto it = by_id.find(ref.node); it != by_id.end()) producers.insert(it->second);
    for (size_t p : producers) {
      consumers[p].push_back(i);
      ++indegree[i];
    }
  }
  std::vector<size_t> order, ready;
  for (size_t i = 0; i < n; ++i)
    if (indegree[i] == 0) ready.push_back(i);
  while (!ready.empty()) {
    auto mn = std::min_element(ready.begin(), ready.end());
    size_t i = *mn;
    ready.erase(mn);
    order.push_back(i);
    for (size_t c : consumers[i])
      if (--indegree[c] == 0) ready.push_back(c);
  }
  if (order.size() != n) {
    std::vector<bool> done(n, false);
    for (size_t i : order) done[i] = true;
    errors.push_back({"nodes", "cycle: " + describe_cycle(nodes, by_id, done)});
    for (size_t i = 0; i < n; ++i)
      if (!done[i]) order.push_back(i);
  }
  return order;
}

}  // namespace iif
