// Running a graph (see executor.h for the rules): run_graph plans (planner.h), executes the plan
// on a tbb::flow::graph, and records the result.
#include "iif/executor.h"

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
#include "planner.h"

namespace iif {
namespace {

using Clock = std::chrono::steady_clock;
using LogFn = std::function<void(const LogEvent&)>;
using internal::dependency_reason;
using internal::failed_upstream;
using internal::load_cached;
using internal::node_label;
using internal::NodeState;
using internal::Outcome;
using internal::peak_rss_bytes;
using internal::Plan;
using internal::plan_run;
using internal::requested_outputs;
using internal::RunPlan;
using internal::WarnFn;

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


namespace {

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// One default log line per event on stderr: warnings and errors, and info when `verbose`.
LogFn stderr_log(bool verbose, std::mutex& mutex) {
  return [verbose, &mutex](const LogEvent& e) {
    if (e.level < LogLevel::Warning && !verbose) return;
    const char* tag = e.level == LogLevel::Error ? "error" : e.level == LogLevel::Warning ? "warning" : "info";
    std::lock_guard lock(mutex);
    if (e.node.empty())
      std::fprintf(stderr, "%s: %s\n", tag, e.message.c_str());
    else
      std::fprintf(stderr, "%s: %s: %s\n", tag, e.node.c_str(), e.message.c_str());
  };
}

// The execute phase: the plan's Run nodes on a tbb::flow::graph, one continue_node each and an
// edge per producer that also runs, so independent branches run concurrently. Fills in each such
// node's NodeState (outcome, values, record) and stores what it computed in the cache; adds
// warnings and --verify mismatches to the result.
class Execution {
 public:
  Execution(const Graph& graph, const Registry& registry, const RunOptions& options, RunPlan& plan, RunResult& result,
            std::mutex& mutex, const LogFn& log, const WarnFn& warn, Clock::time_point t0)
      : graph_(graph), registry_(registry), options_(options), cache_(options.cache), plan_(plan), result_(result),
        mutex_(mutex), log_(log), warn_(warn), t0_(t0) {}

  // Runs every planned node (or until the run is cancelled) and returns when all have ended.
  void run();

  // Why a node that did not finish was cancelled: the fail-fast failure, else the interrupt.
  std::string cancel_reason() {
    if (failed_fast_.load()) {
      std::lock_guard lock(mutex_);
      return "fail-fast: the run stopped when node '" + first_failed_ + "' failed";
    }
    return "the run was interrupted";
  }

 private:
  // Cancellation of the whole run: an external flag, SIGINT, or (fail_fast) the first failure.
  // Without fail_fast a failure only cancels the failed node's dependants (execute()).
  bool interrupted() const {
    return g_interrupted.load(std::memory_order_relaxed) ||
           (options_.cancel && options_.cancel->load(std::memory_order_relaxed));
  }

  void execute(size_t i);
  std::optional<std::map<std::string, ValuePtr>> gather_inputs(const GraphNode& node) const;
  bool read_other_process_entry(const GraphNode& node, NodeState& st, double waited_s);
  void run_node(const GraphNode& node, NodeState& st, ExecContext& ctx);
  void fail(const GraphNode& node, NodeState& st, const std::string& error);
  void keep_outputs(const GraphNode& node, NodeState& st, ExecContext& ctx);
  void verify_against_cache(const GraphNode& node, const NodeState& st, const std::map<std::string, ValuePtr>& outputs);
  void cancel(NodeState& st) {
    st.outcome = Outcome::Cancelled;
    st.message = cancel_reason();
  }
  void report_finished(const GraphNode& node, const char* status, double seconds, const std::string& note = "");

  const Graph& graph_;
  const Registry& registry_;
  const RunOptions& options_;
  Cache* cache_;
  RunPlan& plan_;
  RunResult& result_;
  std::mutex& mutex_;  // guards result_.verify_mismatches, first_failed_, progress printing
  const LogFn& log_;
  const WarnFn& warn_;
  const Clock::time_point t0_;
  tbb::task_group_context tgc_;
  std::atomic<bool> failed_fast_{false};
  std::string first_failed_;  // the node whose failure stopped a fail_fast run
  std::function<bool()> is_cancelled_ = [this] { return failed_fast_.load(std::memory_order_relaxed) || interrupted(); };
  std::atomic<size_t> finished_{0};
};

void Execution::run() {
  const std::vector<size_t>& to_run = plan_.to_run;
  if (to_run.empty()) return;
  std::optional<tbb::global_control> threads;
  if (options_.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, options_.threads);
  tbb::flow::graph g(tgc_);
  tbb::flow::broadcast_node<tbb::flow::continue_msg> start(g);
  std::vector<std::unique_ptr<tbb::flow::continue_node<tbb::flow::continue_msg>>> fnodes(graph_.nodes.size());
  for (size_t i : to_run)
    fnodes[i] = std::make_unique<tbb::flow::continue_node<tbb::flow::continue_msg>>(
        g, [this, i](const tbb::flow::continue_msg&) { execute(i); });
  for (size_t i : to_run) {
    std::set<size_t> producers;
    for (const auto& [port, ref] : graph_.nodes[i].inputs) {
      size_t p = plan_.index.at(ref.node);
      if (plan_.state[p].plan == Plan::Run) producers.insert(p);
    }
    if (producers.empty())
      tbb::flow::make_edge(start, *fnodes[i]);
    else
      for (size_t p : producers) tbb::flow::make_edge(*fnodes[p], *fnodes[i]);
  }
  start.try_put(tbb::flow::continue_msg());
  g.wait_for_all();
}

// One flow-graph node's body. Producers that run are its flow-graph predecessors, so their
// outcome is final (and visible) here; a node whose producer failed or was cancelled still gets
// called, and cancels.
void Execution::execute(size_t i) {
  const GraphNode& node = graph_.nodes[i];
  NodeState& st = plan_.state[i];
  if (auto roots = failed_upstream(node, plan_.state, plan_.index); !roots.empty()) {
    st.outcome = Outcome::Cancelled;
    st.message = dependency_reason(roots);
    st.failed_roots = std::move(roots);
    return;
  }
  auto inputs = gather_inputs(node);
  if (!inputs || is_cancelled_()) return cancel(st);
  // Another process on the same disk cache (a Slurm task, a second terminal) may be computing
  // this very node: wait for its entry and read it rather than compute it twice. The lock is
  // held until this node's entry is stored (or it failed).
  std::unique_ptr<CacheLock> entry_lock;
  if (cache_ && cache_->disk() && node.def->cache == CachePolicy::Disk && !options_.verify) {
    CacheClaim claim = claim_cache_entry(*cache_->disk(), st.record.key, is_cancelled_, options_.cache_lock);
    if (!claim.note.empty()) warn_(node_label(node) + ": " + claim.note);
    if (claim.ready && read_other_process_entry(node, st, claim.waited_s)) return;
    entry_lock = std::move(claim.lock);
    if (is_cancelled_()) return cancel(st);
  }
  ExecContext ctx(node, std::move(*inputs), is_cancelled_, log_, options_.progress);
  run_node(node, st, ctx);
  if (st.outcome != Outcome::Pending)
    return report_finished(node, st.outcome == Outcome::Failed ? "FAILED" : "cancelled", st.record.seconds);
  keep_outputs(node, st, ctx);
  report_finished(node, to_string(st.record.status), st.record.seconds);
}

// The node's input values from its producers' states; nullopt when one is missing (a producer
// cancelled by an interrupt or fail_fast).
std::optional<std::map<std::string, ValuePtr>> Execution::gather_inputs(const GraphNode& node) const {
  std::map<std::string, ValuePtr> inputs;
  for (const auto& [port, ref] : node.inputs) {
    const NodeState& src = plan_.state[plan_.index.at(ref.node)];
    auto it = src.values.find(ref.port);
    if (it == src.values.end()) return std::nullopt;
    inputs[port] = it->second;
  }
  return inputs;
}

// The entry another process stored while this one waited for its lock, loaded as a cache hit
// (recorded with the stored metrics); false when it cannot be read, and the node runs.
bool Execution::read_other_process_entry(const GraphNode& node, NodeState& st, double waited_s) {
  std::string w;
  st.cached_meta = cache_->find_meta(st.record.key, true, &w);
  if (!w.empty()) warn_(w);
  if (!st.cached_meta || !load_cached(*cache_, registry_, node, st, warn_)) return false;
  st.record.seconds += waited_s;
  st.plan = Plan::Cached;
  st.outcome = Outcome::Done;
  char note[96];
  std::snprintf(note, sizeof note, " (computed by another process; waited %.1f s)", waited_s);
  report_finished(node, "cached", st.record.seconds, note);
  return true;
}

// Runs the node's own code and times it into st.record. Leaves st.outcome Pending when it
// succeeded; else Failed (with the error) or Cancelled.
void Execution::run_node(const GraphNode& node, NodeState& st, ExecContext& ctx) {
  const auto start = Clock::now();
  st.record.start_s = std::chrono::duration<double>(start - t0_).count();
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
  if (error.empty() && is_cancelled_()) cancelled = true;
  const auto end = Clock::now();
  st.record.end_s = std::chrono::duration<double>(end - t0_).count();
  st.record.seconds = st.record.compute_seconds = st.record.end_s - st.record.start_s;
  st.record.peak_rss_bytes = peak_rss_bytes();
  if (!error.empty()) {
    fail(node, st, error);
  } else if (cancelled) {
    cancel(st);
    tgc_.cancel_group_execution();
  }
}

// A node that threw: with fail_fast the whole run stops; else only its dependants are cancelled.
void Execution::fail(const GraphNode& node, NodeState& st, const std::string& error) {
  st.outcome = Outcome::Failed;
  st.message = error;
  if (options_.fail_fast) {
    {
      std::lock_guard lock(mutex_);
      if (first_failed_.empty()) first_failed_ = node.id;
    }
    failed_fast_ = true;
    tgc_.cancel_group_execution();
  } else {
    // A progress note for people watching a long run (shown with progress); the failure
    // itself is reported in the result, which the caller prints at the end.
    log_({LogLevel::Info, node.id, "failed: " + error + " (its dependants are cancelled; the rest keeps running)"});
  }
}

// A node that succeeded: its record, --verify's comparison with the cached entry, the cache
// entry (values, then meta), and its values for its consumers.
void Execution::keep_outputs(const GraphNode& node, NodeState& st, ExecContext& ctx) {
  st.record.status = ctx.skipped ? NodeStatus::Skipped : NodeStatus::Ran;
  st.record.reason = ctx.skip_reason;
  st.record.metrics = ctx.metrics;
  NodeMeta meta;
  for (const auto& out : node.def->schema.outputs) meta.outputs.emplace_back(out.name, ctx.outputs[out.name]->type_name());
  meta.metrics = ctx.metrics;
  meta.skipped = ctx.skipped;
  meta.skip_reason = ctx.skip_reason;
  meta.seconds = st.record.compute_seconds;
  if (options_.verify && cache_ && st.cached_meta) verify_against_cache(node, st, ctx.outputs);
  if (cache_) {
    std::vector<std::string> warnings;
    cache_->store(st.record.key, meta, ctx.outputs, node.def->cache, registry_, &warnings);
    for (auto& w : warnings) warn_(std::move(w));
  }
  st.values = std::move(ctx.outputs);
  st.outcome = Outcome::Done;
}

// --verify: each output whose content hash differs from the cached value's is a mismatch.
void Execution::verify_against_cache(const GraphNode& node, const NodeState& st,
                                     const std::map<std::string, ValuePtr>& outputs) {
  for (const auto& [port, value] : outputs) {
    std::string w;
    ValuePtr old = cache_->load_value(st.record.key, port, registry_, node.def->cache == CachePolicy::Disk, &w);
    // Timing fields of a Json report change every run; they are not the output (verify.h).
    if (old && verify_hash(*old) != verify_hash(*value)) {
      std::lock_guard lock(mutex_);
      result_.verify_mismatches.push_back(node_label(node) + " version " + std::to_string(node.def->schema.version) +
                                          ": output '" + port +
                                          "' differs from its cached value; did the node change without a version bump?");
    }
  }
}

// Counts a node that ended and, with progress, prints its line "[k/n] id status seconds type".
void Execution::report_finished(const GraphNode& node, const char* status, double seconds, const std::string& note) {
  size_t k = ++finished_;
  if (!options_.progress) return;
  std::lock_guard lock(mutex_);
  std::fprintf(stderr, "[%zu/%zu] %-24s %-8s %8.3f s  %s%s\n", k, plan_.to_run.size(), node.id.c_str(), status, seconds,
               node.type.c_str(), note.c_str());
}

// record: the report's node records in topological order — what ran, was loaded, failed or was
// cancelled, and what the cache held without being needed (so that a warm run still reports
// every metric of the pipeline) — with their metrics, failures and cancellations. Takes the
// states after execution and why an unfinished node was cancelled.
void record_nodes(const Graph& graph, RunPlan& plan, Cache* cache, const std::string& cancel_reason, RunResult& result) {
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    if (!plan.in_closure[i]) continue;
    NodeState& st = plan.state[i];
    const GraphNode& node = graph.nodes[i];
    if ((st.plan == Plan::Run && st.outcome != Outcome::Done) || (st.plan == Plan::Blocked && !st.ports_needed.empty())) {
      // Failed or cancelled (a flow-graph node that a cancelled group never started is still
      // Pending). Its metrics may be partial: none are published.
      if (st.outcome == Outcome::Pending) {
        st.outcome = Outcome::Cancelled;
        st.message = cancel_reason;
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
}

// record: every requested output that was produced (also when other branches failed), and why
// each other one was not.
void collect_outputs(const RunPlan& plan, RunResult& result) {
  for (const auto& [name, ref] : plan.requested) {
    const NodeState& st = plan.state[plan.index.at(ref.node)];
    if (auto it = st.values.find(ref.port); it != st.values.end())
      result.outputs[name] = it->second;
    else
      result.missing_outputs[name] = "node '" + ref.node + "' " +
                                     (st.outcome == Outcome::Failed ? "failed" : "was cancelled: " + st.message);
  }
}

// record: the run's status and one-line error, from its failures and cancellations.
void set_status(RunResult& result) {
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
}

}  // namespace

RunResult run_graph(const Graph& graph, const Registry& registry, const RunOptions& options) {
  const auto t0 = Clock::now();
  RunResult result;
  std::mutex mutex;  // guards result.warnings, the first failure, progress printing
  const LogFn log = options.log ? options.log : stderr_log(options.progress, mutex);
  const WarnFn warn = [&](std::string message) {
    log({LogLevel::Warning, "", message});
    std::lock_guard lock(mutex);
    result.warnings.push_back(std::move(message));
  };
  // plan
  RunPlan plan = plan_run(graph, requested_outputs(graph, options.outputs), registry,
                          {options.cache, options.verify, options.fail_fast}, warn);
  if (plan.fingerprint_failure) {
    result.status = RunResult::Status::Failed;
    result.failures.push_back(*plan.fingerprint_failure);
    result.error = result.failures.back().str();
    result.seconds = seconds_since(t0);
    return result;
  }
  // execute
  Execution execution(graph, registry, options, plan, result, mutex, log, warn, t0);
  execution.run();
  // record
  record_nodes(graph, plan, options.cache, execution.cancel_reason(), result);
  collect_outputs(plan, result);
  set_status(result);
  result.seconds = seconds_since(t0);
  return result;
}

}  // namespace iif
