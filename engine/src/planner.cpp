// The planner (planner.h): the requested outputs, the cache keys, and for each needed node
// whether it is loaded from the cache or runs.
#include "planner.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>

namespace iif {
namespace internal {
namespace {

using Clock = std::chrono::steady_clock;

// plan: the nodes upstream of a requested output, and those outputs' own nodes. Walks the graph
// consumers first (reverse topological order), so one pass reaches every producer.
std::vector<bool> upstream_closure(const Graph& graph, const RequestedOutputs& requested,
                                   const std::map<std::string, size_t>& index) {
  std::vector<bool> in_closure(graph.nodes.size(), false);
  for (const auto& [name, ref] : requested) in_closure[index.at(ref.node)] = true;
  for (size_t i = graph.nodes.size(); i-- > 0;)
    if (in_closure[i])
      for (const auto& [port, ref] : graph.nodes[i].inputs) in_closure[index.at(ref.node)] = true;
  return in_closure;
}

// plan: the key of every node of the closure, producers first, into its record. A node whose
// fingerprint throws has no key, and neither has anything downstream of it: those are Blocked
// (failed / cancelled) before anything runs, and the rest of the graph goes on. With fail_fast
// the first such node stops planning instead: returns false with plan.fingerprint_failure set.
bool assign_keys(const Graph& graph, bool fail_fast, RunPlan& plan) {
  std::map<std::string, Hash128> keys;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    if (!plan.in_closure[i]) continue;
    const GraphNode& node = graph.nodes[i];
    NodeState& st = plan.state[i];
    st.record.id = node.id;
    st.record.type = node.type;
    if (auto roots = failed_upstream(node, plan.state, plan.index); !roots.empty()) {
      st.plan = Plan::Blocked;
      st.outcome = Outcome::Cancelled;
      st.message = dependency_reason(roots);
      st.failed_roots = std::move(roots);
      continue;
    }
    try {
      keys[node.id] = node_key(node, keys);
    } catch (const std::exception& e) {
      if (fail_fast) {
        plan.fingerprint_failure = NodeFailure{node.id, node.type, std::string("fingerprint: ") + e.what()};
        return false;
      }
      st.plan = Plan::Blocked;
      st.outcome = Outcome::Failed;
      st.message = std::string("fingerprint: ") + e.what();
      continue;
    }
    st.record.key = keys[node.id];
  }
  return true;
}

// plan: from the requested outputs backwards (reverse topological order), each needed node is
// Cached when its entry is found and its needed ports load (not with verify), else Run, and then
// the ports its inputs read become needed.
void choose_cached_or_run(const Graph& graph, const Registry& registry, const PlanOptions& options,
                          const WarnFn& warn, RunPlan& plan) {
  std::vector<NodeState>& state = plan.state;
  for (const auto& [name, ref] : plan.requested) state[plan.index.at(ref.node)].ports_needed.insert(ref.port);
  Cache* cache = options.cache;
  for (size_t i = graph.nodes.size(); i-- > 0;) {
    if (!plan.in_closure[i] || state[i].ports_needed.empty()) continue;
    const GraphNode& node = graph.nodes[i];
    NodeState& st = state[i];
    if (st.plan == Plan::Blocked) {
      // Nothing here can run; only the blocked chain up to its failed node is needed (to be
      // reported), not the healthy producers that would have fed it.
      for (const auto& [port, ref] : node.inputs)
        if (state[plan.index.at(ref.node)].plan == Plan::Blocked) state[plan.index.at(ref.node)].ports_needed.insert(ref.port);
      continue;
    }
    const CachePolicy policy = node.def->cache;
    const bool allow_disk = policy == CachePolicy::Disk;
    st.plan = Plan::Run;
    if (cache && policy != CachePolicy::None) {
      std::string warning;
      st.cached_meta = cache->find_meta(st.record.key, allow_disk, &warning);
      if (!warning.empty()) warn(warning);
      if (st.cached_meta && !options.verify && load_cached(*cache, registry, node, st, warn)) st.plan = Plan::Cached;
    }
    if (st.plan == Plan::Run)
      for (const auto& [port, ref] : node.inputs) state[plan.index.at(ref.node)].ports_needed.insert(ref.port);
  }
}

}  // namespace

std::string node_label(const GraphNode& n) { return "node '" + n.id + "' (" + n.type + ")"; }

Hash128 node_key(const GraphNode& n, const std::map<std::string, Hash128>& keys) {
  Hasher h;
  h.str("iif.node.v1").str(n.type).pod(static_cast<int64_t>(n.def->schema.version)).str(n.params.dump());
  if (n.def->fingerprint) h.str("fingerprint").hash(n.def->fingerprint(n.params));
  for (const auto& [port, ref] : n.inputs) h.str(port).hash(keys.at(ref.node)).str(ref.port);
  h.pod(n.seed);
  return h.finish();
}

uint64_t peak_rss_bytes() {
  struct rusage ru {};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0;
  return static_cast<uint64_t>(ru.ru_maxrss) * 1024;  // Linux reports KiB
}

std::string dependency_reason(const std::set<std::string>& roots) {
  std::string names;
  for (const auto& r : roots) names += (names.empty() ? "'" : ", '") + r + "'";
  return roots.size() == 1 ? "needs the output of failed node " + names : "needs the outputs of failed nodes " + names;
}

std::set<std::string> failed_upstream(const GraphNode& node, const std::vector<NodeState>& state,
                                      const std::map<std::string, size_t>& index) {
  std::set<std::string> roots;
  for (const auto& [port, ref] : node.inputs) {
    const NodeState& src = state[index.at(ref.node)];
    if (src.outcome == Outcome::Failed) roots.insert(ref.node);
    if (src.outcome == Outcome::Cancelled) roots.insert(src.failed_roots.begin(), src.failed_roots.end());
  }
  return roots;
}

bool load_cached(Cache& cache, const Registry& registry, const GraphNode& node, NodeState& st, const WarnFn& warn) {
  const auto t_load = Clock::now();
  for (const auto& port : st.ports_needed) {
    std::string w;
    ValuePtr v = cache.load_value(st.record.key, port, registry, node.def->cache == CachePolicy::Disk, &w);
    if (!w.empty()) warn(node_label(node) + ": " + w);
    if (!v) {
      st.values.clear();
      st.cached_meta.reset();
      return false;
    }
    st.values[port] = std::move(v);
  }
  st.record.seconds = std::chrono::duration<double>(Clock::now() - t_load).count();
  st.record.peak_rss_bytes = peak_rss_bytes();
  return true;
}

RequestedOutputs requested_outputs(const Graph& graph, const std::vector<std::string>& names) {
  if (names.empty()) return graph.outputs;
  RequestedOutputs requested;
  std::vector<GraphError> errors;
  for (const auto& name : names) {
    auto it = std::find_if(graph.outputs.begin(), graph.outputs.end(), [&](const auto& o) { return o.first == name; });
    if (it == graph.outputs.end()) {
      std::string known;
      for (const auto& o : graph.outputs) known += (known.empty() ? "" : ", ") + o.first;
      errors.push_back({"--output " + name, "the graph has no output '" + name + "' (outputs: " + known + ")"});
    } else {
      requested.push_back(*it);
    }
  }
  if (!errors.empty()) throw GraphValidationError(std::move(errors));
  return requested;
}

RunPlan plan_run(const Graph& graph, RequestedOutputs requested, const Registry& registry, const PlanOptions& options,
                 const WarnFn& warn) {
  RunPlan plan;
  plan.requested = std::move(requested);
  plan.state.resize(graph.nodes.size());
  for (size_t i = 0; i < graph.nodes.size(); ++i) plan.index[graph.nodes[i].id] = i;
  plan.in_closure = upstream_closure(graph, plan.requested, plan.index);
  if (!assign_keys(graph, options.fail_fast, plan)) return plan;
  choose_cached_or_run(graph, registry, options, warn, plan);
  for (size_t i = 0; i < graph.nodes.size(); ++i)
    if (plan.state[i].plan == Plan::Run) plan.to_run.push_back(i);
  return plan;
}

}  // namespace internal

std::map<std::string, Hash128> compute_keys(const Graph& graph) {
  std::map<std::string, Hash128> keys;
  for (const auto& n : graph.nodes) keys[n.id] = internal::node_key(n, keys);  // topological: producers first
  return keys;
}

}  // namespace iif
