// Planning and execution of a graph (see executor.h for the plan's rules).
#include "iif/executor.h"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <set>

#include <tbb/flow_graph.h>
#include <tbb/global_control.h>
#include <tbb/task_group.h>

#include "iif/verify.h"

namespace iif {
namespace {

using Clock = std::chrono::steady_clock;

uint64_t peak_rss_bytes() {
  struct rusage ru {};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0;
  return static_cast<uint64_t>(ru.ru_maxrss) * 1024;  // Linux reports KiB
}

std::string node_label(const GraphNode& n) { return "node '" + n.id + "' (" + n.type + ")"; }

Hash128 node_key(const GraphNode& n, const std::map<std::string, Hash128>& keys) {
  Hasher h;
  h.str("iif.node.v1").str(n.type).pod(static_cast<int64_t>(n.def->schema.version)).str(n.params.dump());
  if (n.def->fingerprint) h.str("fingerprint").hash(n.def->fingerprint(n.params));
  for (const auto& [port, ref] : n.inputs) h.str(port).hash(keys.at(ref.node)).str(ref.port);
  h.pod(n.seed);
  return h.finish();
}

// Blocked: cannot run because its own fingerprint or an upstream node's failed at planning time.
enum class Plan { Unused, Cached, Run, Blocked };

// How a node that was planned to run (or blocked) ended.
enum class Outcome { Pending, Done, Failed, Cancelled };

struct NodeState {
  Plan plan = Plan::Unused;
  Outcome outcome = Outcome::Pending;
  std::string message;                         // Failed: the error; Cancelled: why
  std::set<std::string> failed_roots;          // Cancelled by dependency: the failed nodes upstream
  std::set<std::string> ports_needed;          // ports somebody reads (a running consumer, an output)
  std::map<std::string, ValuePtr> values;      // port -> value (loaded or computed)
  std::optional<NodeMeta> cached_meta;         // for Cached, and for --verify of a node that would hit
  NodeRecord record;
};

// "needs the output of failed node 'fit'" / "needs the outputs of failed nodes 'a', 'b'".
std::string dependency_reason(const std::set<std::string>& roots) {
  std::string names;
  for (const auto& r : roots) names += (names.empty() ? "'" : ", '") + r + "'";
  return roots.size() == 1 ? "needs the output of failed node " + names : "needs the outputs of failed nodes " + names;
}

// The failed nodes a consumer of `node`'s outputs is blocked by (empty: the producers are fine).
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

// What a running node sees.
class ExecContext final : public NodeContext {
 public:
  ExecContext(const GraphNode& node, std::map<std::string, ValuePtr> inputs, const std::function<bool()>& cancelled,
              const std::function<void(const LogEvent&)>& log, bool progress)
      : node_(node), inputs_(std::move(inputs)), cancelled_(cancelled), log_(log), progress_(progress) {}

  const std::string& node_id() const override { return node_.id; }
  const NodeSchema& schema() const override { return node_.def->schema; }
  const nlohmann::json& params() const override { return node_.params; }
  ValuePtr input(std::string_view port) const override {
    auto it = inputs_.find(std::string(port));
    if (it != inputs_.end()) return it->second;
    if (!node_.def->schema.find_input(port))
      throw NodeError("'" + std::string(port) + "' is not an input port of " + node_.type);
    return nullptr;
  }
  void output(std::string_view port, ValuePtr value) override {
    const PortSpec* spec = node_.def->schema.find_output(port);
    if (!spec) throw NodeError("'" + std::string(port) + "' is not an output port of " + node_.type);
    if (!value) throw NodeError("output '" + std::string(port) + "' set to null");
    if (spec->type != "Any" && value->type_name() != spec->type)
      throw NodeError("output '" + std::string(port) + "' is declared " + spec->type + " but the node produced a " +
                      value->type_name());
    outputs[std::string(port)] = std::move(value);
  }
  uint64_t seed() const override { return node_.seed; }
  void progress(double fraction, std::string_view message) override {
    if (!progress_) return;
    auto now = Clock::now();
    if (now - last_progress_ < std::chrono::milliseconds(500) && fraction < 1.0) return;
    last_progress_ = now;
    std::string line = "  " + node_.id + ": " + std::to_string(static_cast<int>(fraction * 100)) + "%";
    if (!message.empty()) line += " " + std::string(message);
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  bool cancelled() const override { return cancelled_(); }
  void log(LogLevel level, std::string_view message) override { log_({level, node_.id, std::string(message)}); }
  void skip(std::string_view reason) override {
    skipped = true;
    skip_reason = reason;
  }
  void metric(std::string_view name, double value) override { metrics[std::string(name)] = value; }

  std::map<std::string, ValuePtr> outputs;
  std::map<std::string, double> metrics;
  bool skipped = false;
  std::string skip_reason;

 private:
  const GraphNode& node_;
  std::map<std::string, ValuePtr> inputs_;
  const std::function<bool()>& cancelled_;
  const std::function<void(const LogEvent&)>& log_;
  bool progress_;
  Clock::time_point last_progress_{};
};

std::atomic<bool> g_interrupted{false};
extern "C" void iif_on_sigint(int) { g_interrupted.store(true); }

}  // namespace

const char* to_string(NodeStatus s) {
  switch (s) {
    case NodeStatus::Ran: return "ran";
    case NodeStatus::Cached: return "cached";
    case NodeStatus::Skipped: return "skipped";
    case NodeStatus::Failed: return "failed";
    case NodeStatus::Cancelled: return "cancelled";
  }
  return "?";
}

std::string NodeFailure::str() const { return "node '" + node + "' (" + type + "): " + message; }

size_t RunResult::count(NodeStatus s) const {
  size_t n = 0;
  for (const auto& r : nodes) n += r.status == s;
  return n;
}

const NodeRecord* RunResult::find(std::string_view id) const {
  for (const auto& r : nodes)
    if (r.id == id) return &r;
  return nullptr;
}

std::atomic<bool>& interrupt_flag() { return g_interrupted; }

void install_sigint_handler() {
  struct sigaction sa {};
  sa.sa_handler = iif_on_sigint;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

std::map<std::string, Hash128> compute_keys(const Graph& graph) {
  std::map<std::string, Hash128> keys;
  for (const auto& n : graph.nodes) keys[n.id] = node_key(n, keys);  // topological: producers first
  return keys;
}

RunResult run_graph(const Graph& graph, const Registry& registry, const RunOptions& options) {
  const auto t0 = Clock::now();
  auto since_start = [&t0] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  RunResult result;
  std::mutex mutex;  // guards result.warnings, first error, progress printing

  std::function<void(const LogEvent&)> log = options.log;
  if (!log) {
    bool verbose = options.progress;
    log = [verbose, &mutex](const LogEvent& e) {
      if (e.level < LogLevel::Warning && !verbose) return;
      const char* tag = e.level == LogLevel::Error ? "error" : e.level == LogLevel::Warning ? "warning" : "info";
      std::lock_guard lock(mutex);
      if (e.node.empty())
        std::fprintf(stderr, "%s: %s\n", tag, e.message.c_str());
      else
        std::fprintf(stderr, "%s: %s: %s\n", tag, e.node.c_str(), e.message.c_str());
    };
  }
  auto warn = [&](std::string message) {
    log({LogLevel::Warning, "", message});
    std::lock_guard lock(mutex);
    result.warnings.push_back(std::move(message));
  };

  // Requested outputs.
  std::vector<std::pair<std::string, PortRef>> requested;
  if (options.outputs.empty()) {
    requested = graph.outputs;
  } else {
    std::vector<GraphError> errors;
    for (const auto& name : options.outputs) {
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
  }

  const size_t n = graph.nodes.size();
  std::vector<NodeState> state(n);
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < n; ++i) index[graph.nodes[i].id] = i;

  // The upstream closure of the requested outputs; keys for it, producers first.
  std::vector<bool> in_closure(n, false);
  for (const auto& [name, ref] : requested) in_closure[index.at(ref.node)] = true;
  for (size_t i = n; i-- > 0;)
    if (in_closure[i])
      for (const auto& [port, ref] : graph.nodes[i].inputs) in_closure[index.at(ref.node)] = true;
  // A node whose fingerprint throws has no key, and neither has anything downstream of it: those
  // are blocked (failed / cancelled) before anything runs; the rest of the graph goes on.
  std::map<std::string, Hash128> keys;
  for (size_t i = 0; i < n; ++i) {
    if (!in_closure[i]) continue;
    const GraphNode& node = graph.nodes[i];
    NodeState& st = state[i];
    st.record.id = node.id;
    st.record.type = node.type;
    if (auto roots = failed_upstream(node, state, index); !roots.empty()) {
      st.plan = Plan::Blocked;
      st.outcome = Outcome::Cancelled;
      st.message = dependency_reason(roots);
      st.failed_roots = std::move(roots);
      continue;
    }
    try {
      keys[node.id] = node_key(node, keys);
    } catch (const std::exception& e) {
      if (options.fail_fast) {
        result.status = RunResult::Status::Failed;
        result.failures.push_back({node.id, node.type, std::string("fingerprint: ") + e.what()});
        result.error = result.failures.back().str();
        result.seconds = since_start();
        return result;
      }
      st.plan = Plan::Blocked;
      st.outcome = Outcome::Failed;
      st.message = std::string("fingerprint: ") + e.what();
      continue;
    }
    st.record.key = keys[node.id];
  }

  // Plan, consumers before producers (reverse topological order).
  for (const auto& [name, ref] : requested) state[index.at(ref.node)].ports_needed.insert(ref.port);
  Cache* cache = options.cache;
  // The ports somebody reads of a node whose meta entry st.cached_meta was found, loaded into
  // st.values; false (and nothing kept) when one cannot be read.
  auto load_cached = [&](const GraphNode& node, NodeState& st) {
    const auto t_load = Clock::now();
    for (const auto& port : st.ports_needed) {
      std::string w;
      ValuePtr v = cache->load_value(st.record.key, port, registry, node.def->cache == CachePolicy::Disk, &w);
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
  };
  for (size_t i = n; i-- > 0;) {
    if (!in_closure[i] || state[i].ports_needed.empty()) continue;
    const GraphNode& node = graph.nodes[i];
    NodeState& st = state[i];
    if (st.plan == Plan::Blocked) {
      // Nothing here can run; only the blocked chain up to its failed node is needed (to be
      // reported), not the healthy producers that would have fed it.
      for (const auto& [port, ref] : node.inputs)
        if (state[index.at(ref.node)].plan == Plan::Blocked) state[index.at(ref.node)].ports_needed.insert(ref.port);
      continue;
    }
    const Hash128 key = keys[node.id];
    const CachePolicy policy = node.def->cache;
    const bool allow_disk = policy == CachePolicy::Disk;
    st.plan = Plan::Run;
    if (cache && policy != CachePolicy::None) {
      std::string warning;
      st.cached_meta = cache->find_meta(key, allow_disk, &warning);
      if (!warning.empty()) warn(warning);
      if (st.cached_meta && !options.verify && load_cached(node, st)) st.plan = Plan::Cached;
    }
    if (st.plan == Plan::Run)
      for (const auto& [port, ref] : node.inputs) state[index.at(ref.node)].ports_needed.insert(ref.port);
  }

  // Cancellation of the whole run: an external flag, SIGINT, or (fail_fast) the first failure.
  // Without fail_fast a failure only cancels the failed node's dependants (execute() below).
  std::atomic<bool> failed_fast{false};
  std::string first_failed;  // the node whose failure stopped a fail_fast run
  auto interrupted = [&] {
    return g_interrupted.load(std::memory_order_relaxed) || (options.cancel && options.cancel->load(std::memory_order_relaxed));
  };
  std::function<bool()> is_cancelled = [&] { return failed_fast.load(std::memory_order_relaxed) || interrupted(); };
  auto run_cancel_reason = [&]() -> std::string {
    if (failed_fast.load()) {
      std::lock_guard lock(mutex);
      return "fail-fast: the run stopped when node '" + first_failed + "' failed";
    }
    return "the run was interrupted";
  };

  std::vector<size_t> to_run;
  for (size_t i = 0; i < n; ++i)
    if (state[i].plan == Plan::Run) to_run.push_back(i);
  std::atomic<size_t> finished{0};

  tbb::task_group_context tgc;
  // Producers that run are this node's flow-graph predecessors, so their outcome is final (and
  // visible) here; a node whose producer failed or was cancelled still gets called, and cancels.
  auto execute = [&](size_t i) {
    const GraphNode& node = graph.nodes[i];
    NodeState& st = state[i];
    if (auto roots = failed_upstream(node, state, index); !roots.empty()) {
      st.outcome = Outcome::Cancelled;
      st.message = dependency_reason(roots);
      st.failed_roots = std::move(roots);
      return;
    }
    std::map<std::string, ValuePtr> inputs;
    bool inputs_missing = false;
    for (const auto& [port, ref] : node.inputs) {
      const NodeState& src = state[index.at(ref.node)];
      auto it = src.values.find(ref.port);
      if (it == src.values.end()) {
        inputs_missing = true;  // a producer cancelled by an interrupt / fail_fast
        break;
      }
      inputs[port] = it->second;
    }
    if (inputs_missing || is_cancelled()) {
      st.outcome = Outcome::Cancelled;
      st.message = run_cancel_reason();
      return;
    }
    // Another process on the same disk cache (a Slurm task, a second terminal) may be computing
    // this very node: wait for its entry and read it rather than compute it twice. The lock is
    // held until this node's entry is stored (or it failed).
    std::unique_ptr<CacheLock> entry_lock;
    if (cache && cache->disk() && node.def->cache == CachePolicy::Disk && !options.verify) {
      CacheClaim claim = claim_cache_entry(*cache->disk(), st.record.key, is_cancelled, options.cache_lock);
      if (!claim.note.empty()) warn(node_label(node) + ": " + claim.note);
      if (claim.ready) {
        std::string w;
        st.cached_meta = cache->find_meta(st.record.key, true, &w);
        if (!w.empty()) warn(w);
        if (st.cached_meta && load_cached(node, st)) {
          st.record.seconds += claim.waited_s;
          st.plan = Plan::Cached;  // recorded as a cache hit below, with the stored metrics
          st.outcome = Outcome::Done;
          size_t k = ++finished;
          if (options.progress) {
            std::lock_guard lock(mutex);
            std::fprintf(stderr, "[%zu/%zu] %-24s %-8s %8.3f s  %s (computed by another process; waited %.1f s)\n", k,
                         to_run.size(), node.id.c_str(), "cached", st.record.seconds, node.type.c_str(), claim.waited_s);
          }
          return;
        }
      }
      entry_lock = std::move(claim.lock);
      if (is_cancelled()) {
        st.outcome = Outcome::Cancelled;
        st.message = run_cancel_reason();
        return;
      }
    }
    ExecContext ctx(node, std::move(inputs), is_cancelled, log, options.progress);
    const auto start = Clock::now();
    st.record.start_s = std::chrono::duration<double>(start - t0).count();
    std::string error;
    bool cancelled = false;
    try {
      node.def->run(ctx);
      for (const auto& out : node.def->schema.outputs)
        if (!ctx.outputs.count(out.name)) throw NodeError("did not set its output '" + out.name + "'");
    } catch (const Cancelled&) {
      cancelled = true;
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
      error = "unknown exception";
    }
    // Once the run is cancelled, TBB algorithms inside the node return early without an
    // exception; whatever the node produced then may be partial and must not be kept or cached.
    if (error.empty() && is_cancelled()) cancelled = true;
    const auto end = Clock::now();
    st.record.end_s = std::chrono::duration<double>(end - t0).count();
    st.record.seconds = st.record.compute_seconds = st.record.end_s - st.record.start_s;
    st.record.peak_rss_bytes = peak_rss_bytes();
    if (!error.empty()) {
      st.outcome = Outcome::Failed;
      st.message = error;
      if (options.fail_fast) {
        {
          std::lock_guard lock(mutex);
          if (first_failed.empty()) first_failed = node.id;
        }
        failed_fast = true;
        tgc.cancel_group_execution();
      } else {
        // A progress note for people watching a long run (shown with progress); the failure
        // itself is reported in the result, which the caller prints at the end.
        log({LogLevel::Info, node.id, "failed: " + error + " (its dependants are cancelled; the rest keeps running)"});
      }
    } else if (cancelled) {
      st.outcome = Outcome::Cancelled;
      st.message = run_cancel_reason();
      tgc.cancel_group_execution();
    }
    if (st.outcome != Outcome::Pending) {
      size_t k = ++finished;
      if (options.progress) {
        std::lock_guard lock(mutex);
        std::fprintf(stderr, "[%zu/%zu] %-24s %-8s %8.3f s  %s\n", k, to_run.size(), node.id.c_str(),
                     st.outcome == Outcome::Failed ? "FAILED" : "cancelled", st.record.seconds, node.type.c_str());
      }
      return;
    }
    st.record.status = ctx.skipped ? NodeStatus::Skipped : NodeStatus::Ran;
    st.record.reason = ctx.skip_reason;
    st.record.metrics = ctx.metrics;
    NodeMeta meta;
    for (const auto& out : node.def->schema.outputs) meta.outputs.emplace_back(out.name, ctx.outputs[out.name]->type_name());
    meta.metrics = ctx.metrics;
    meta.skipped = ctx.skipped;
    meta.skip_reason = ctx.skip_reason;
    meta.seconds = st.record.compute_seconds;
    if (options.verify && cache && st.cached_meta) {
      for (const auto& [port, value] : ctx.outputs) {
        std::string w;
        ValuePtr old = cache->load_value(st.record.key, port, registry, node.def->cache == CachePolicy::Disk, &w);
        // Timing fields of a Json report change every run; they are not the output (verify.h).
        if (old && verify_hash(*old) != verify_hash(*value)) {
          std::lock_guard lock(mutex);
          result.verify_mismatches.push_back(node_label(node) + " version " + std::to_string(node.def->schema.version) +
                                             ": output '" + port +
                                             "' differs from its cached value; did the node change without a version bump?");
        }
      }
    }
    if (cache) {
      std::vector<std::string> warnings;
      cache->store(st.record.key, meta, ctx.outputs, node.def->cache, registry, &warnings);
      for (auto& w : warnings) warn(std::move(w));
    }
    st.values = std::move(ctx.outputs);
    st.outcome = Outcome::Done;
    size_t k = ++finished;
    if (options.progress) {
      std::lock_guard lock(mutex);
      std::fprintf(stderr, "[%zu/%zu] %-24s %-8s %8.3f s  %s\n", k, to_run.size(), node.id.c_str(),
                   to_string(st.record.status), st.record.seconds, node.type.c_str());
    }
  };

  if (!to_run.empty()) {
    std::optional<tbb::global_control> threads;
    if (options.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, options.threads);
    tbb::flow::graph g(tgc);
    tbb::flow::broadcast_node<tbb::flow::continue_msg> start(g);
    std::vector<std::unique_ptr<tbb::flow::continue_node<tbb::flow::continue_msg>>> fnodes(n);
    for (size_t i : to_run)
      fnodes[i] = std::make_unique<tbb::flow::continue_node<tbb::flow::continue_msg>>(
          g, [&execute, i](const tbb::flow::continue_msg&) { execute(i); });
    for (size_t i : to_run) {
      std::set<size_t> producers;
      for (const auto& [port, ref] : graph.nodes[i].inputs) {
        size_t p = index.at(ref.node);
        if (state[p].plan == Plan::Run) producers.insert(p);
      }
      if (producers.empty())
        tbb::flow::make_edge(start, *fnodes[i]);
      else
        for (size_t p : producers) tbb::flow::make_edge(*fnodes[p], *fnodes[i]);
    }
    start.try_put(tbb::flow::continue_msg());
    g.wait_for_all();
  }

  // Records: what ran, what was loaded, and what the cache held without being needed (so that
  // a warm run still reports every metric of the pipeline).
  for (size_t i = 0; i < n; ++i) {
    if (!in_closure[i]) continue;
    NodeState& st = state[i];
    const GraphNode& node = graph.nodes[i];
    if ((st.plan == Plan::Run && st.outcome != Outcome::Done) || (st.plan == Plan::Blocked && !st.ports_needed.empty())) {
      // Failed or cancelled (a flow-graph node that a cancelled group never started is still
      // Pending). Its metrics may be partial: none are published.
      if (st.outcome == Outcome::Pending) {
        st.outcome = Outcome::Cancelled;
        st.message = run_cancel_reason();
      }
      st.record.reason = st.message;
      if (st.outcome == Outcome::Failed) {
        st.record.status = NodeStatus::Failed;
        result.failures.push_back({node.id, node.type, st.message});
      } else {
        st.record.status = NodeStatus::Cancelled;
        result.cancelled.push_back({node.id, node.type, st.message});
      }
      result.nodes.push_back(st.record);
      continue;
    }
    if (st.plan == Plan::Blocked) continue;
    if (st.plan == Plan::Unused && cache && node.def->cache != CachePolicy::None) {
      std::string w;
      st.cached_meta = cache->find_meta(st.record.key, node.def->cache == CachePolicy::Disk, &w);
      if (!st.cached_meta) continue;
    } else if (st.plan == Plan::Unused) {
      continue;
    }
    if (st.plan != Plan::Run) {
      const NodeMeta& m = *st.cached_meta;
      st.record.from_cache = true;
      st.record.status = m.skipped ? NodeStatus::Skipped : NodeStatus::Cached;
      st.record.reason = m.skip_reason;
      st.record.metrics = m.metrics;
      st.record.compute_seconds = m.seconds;
      st.record.start_s = st.record.end_s = 0;
    }
    for (const auto& [name, v] : st.record.metrics) result.metrics[node.id + "." + name] = v;
    result.nodes.push_back(st.record);
  }

  // Every output that was produced is returned, also when other branches failed.
  for (const auto& [name, ref] : requested) {
    const NodeState& st = state[index.at(ref.node)];
    if (auto it = st.values.find(ref.port); it != st.values.end())
      result.outputs[name] = it->second;
    else
      result.missing_outputs[name] = "node '" + ref.node + "' " +
                                     (st.outcome == Outcome::Failed ? "failed" : "was cancelled: " + st.message);
  }
  if (!result.failures.empty()) {
    result.status = RunResult::Status::Failed;
    if (result.failures.size() == 1) {
      result.error = result.failures[0].str();
    } else {
      result.error = std::to_string(result.failures.size()) + " nodes failed: ";
      for (size_t k = 0; k < result.failures.size(); ++k) result.error += (k ? "; " : "") + result.failures[k].str();
    }
  } else if (!result.cancelled.empty()) {
    result.status = RunResult::Status::Cancelled;
    result.error = "cancelled";
  }
  result.seconds = since_start();
  return result;
}

}  // namespace iif
