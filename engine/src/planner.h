// The planning phase of run_graph (executor.cpp): which nodes the requested outputs need, which
// of those the cache holds, and which must run (the rules: executor.h, docs/architecture.md,
// "Planning"). Internal to the engine: engine/src is not installed with the SDK. It has a header
// of its own so that tests reach the planner without running a node (tests/engine/planner_test.cpp).
#pragma once
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "iif/cache.h"
#include "iif/executor.h"
#include "iif/graph.h"

namespace iif::internal {

// Blocked: cannot run because its own fingerprint or an upstream node's failed at planning time.
enum class Plan { Unused, Cached, Run, Blocked };

// How a node that was planned to run (or blocked) ended.
enum class Outcome { Pending, Done, Failed, Cancelled };

// One node of the graph through a run: planned here, then filled in by execution and recording.
struct NodeState {
  Plan plan = Plan::Unused;
  Outcome outcome = Outcome::Pending;
  std::string message;                         // Failed: the error; Cancelled: why
  std::set<std::string> failed_roots;          // Cancelled by dependency: the failed nodes upstream
  std::set<std::string> ports_needed;          // ports somebody reads (a running consumer, an output)
  std::map<std::string, ValuePtr> values;      // port -> value (loaded or computed)
  std::optional<NodeMeta> cached_meta;         // for Cached, and for --verify of a node that would hit
  NodeRecord record;                           // id, type and key once planned
};

// Graph output name -> the port it comes from.
using RequestedOutputs = std::vector<std::pair<std::string, PortRef>>;

using WarnFn = std::function<void(std::string)>;

struct PlanOptions {
  Cache* cache = nullptr;  // nullptr: nothing is cached, every needed node runs
  bool verify = false;     // needed nodes run even when cached (their meta is still looked up)
  bool fail_fast = false;  // a fingerprint that throws stops planning (RunPlan::fingerprint_failure)
};

struct RunPlan {
  RequestedOutputs requested;
  std::map<std::string, size_t> index;  // node id -> index in graph.nodes
  std::vector<bool> in_closure;         // upstream of a requested output (or one itself)
  std::vector<NodeState> state;         // one per graph node, in graph order
  std::vector<size_t> to_run;           // the nodes planned to run, in topological order
  // fail_fast only: the first node whose fingerprint threw; planning stopped there, nothing runs.
  std::optional<NodeFailure> fingerprint_failure;
};

// The graph outputs called `names`, in that order (every output, in file order, when empty).
// Throws GraphValidationError naming each unknown one ("--output x: the graph has no output ...").
RequestedOutputs requested_outputs(const Graph& graph, const std::vector<std::string>& names);

// Plans a run of `graph` for `requested` against the cache's contents: keys for the upstream
// closure (a node whose fingerprint throws, and everything downstream of it, is Blocked), then
// from the outputs backwards each needed node is Cached (its needed ports loaded into
// NodeState::values) or Run (its inputs become needed). Nodes not needed stay Unused. Cache
// warnings (corrupt entries, which then run) go to `warn`. Touches nothing but the cache.
RunPlan plan_run(const Graph& graph, RequestedOutputs requested, const Registry& registry, const PlanOptions& options,
                 const WarnFn& warn);

// Loads the needed ports of a node whose meta entry st.cached_meta was found into st.values and
// times it into st.record. False (with st.values and st.cached_meta cleared) when one of them
// cannot be read.
bool load_cached(Cache& cache, const Registry& registry, const GraphNode& node, NodeState& st, const WarnFn& warn);

// The failed nodes upstream that `node` cannot run without (empty: its producers are fine).
std::set<std::string> failed_upstream(const GraphNode& node, const std::vector<NodeState>& state,
                                      const std::map<std::string, size_t>& index);

// "needs the output of failed node 'fit'" / "needs the outputs of failed nodes 'a', 'b'".
std::string dependency_reason(const std::set<std::string>& roots);

// The cache key of `n` from its producers' keys (executor.h: compute_keys; docs/architecture.md,
// "Cache keys"). Throws what the node's fingerprint throws.
Hash128 node_key(const GraphNode& n, const std::map<std::string, Hash128>& producer_keys);

// "node 'fit' (ipt.parameter_fit)", for messages.
std::string node_label(const GraphNode& n);

// The process's peak resident set so far, in bytes (0 when unknown).
uint64_t peak_rss_bytes();

}  // namespace iif::internal
