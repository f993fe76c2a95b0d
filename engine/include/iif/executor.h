// The executor: plans which nodes must run (only what the requested outputs need, nothing the
// cache already holds), then runs them on a tbb::flow::graph so that independent branches run
// concurrently.
//
// Failure: a node that throws is Failed; every node that (transitively) reads its outputs is
// Cancelled with a reason naming it; every other node keeps running and is cached as usual, so
// a re-run computes only what is missing. RunOptions::fail_fast instead cancels the whole run at
// the first failure. An interrupt (SIGINT, RunOptions::cancel) always cancels the whole run.
//
// Planning, from the requested outputs backwards: a node is needed when a requested output comes
// from it or a node that must run consumes it. A needed node whose cache entry exists is loaded
// (only the ports somebody reads); one that misses runs, and its inputs become needed. Keys are
// computed from the graph's structure before anything runs, so a fully warm run executes no node
// and only deserialises the requested outputs.
#pragma once
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "iif/cache.h"
#include "iif/cache_lock.h"
#include "iif/graph.h"

namespace iif {

enum class NodeStatus { Ran, Cached, Skipped, Failed, Cancelled };
const char* to_string(NodeStatus s);

struct NodeRecord {
  std::string id, type;
  NodeStatus status = NodeStatus::Ran;
  bool from_cache = false;      // true for "cached", and for a "skipped" node whose entry was reused
  double seconds = 0;           // wall time in this run (running, or loading from the cache)
  double compute_seconds = 0;   // wall time of the run that computed the result (this one or an earlier one)
  double start_s = 0, end_s = 0;  // since the run started; equal when the node did not run here
  uint64_t peak_rss_bytes = 0;  // process peak resident set when the node finished
  Hash128 key;
  std::string reason;           // skip reason; for Failed the error message; for Cancelled why
  std::map<std::string, double> metrics;  // short names
};

// A node that threw (or whose fingerprint did).
struct NodeFailure {
  std::string node, type, message;
  std::string str() const;  // "node 'fit' (ipt.fit): <message>"
};

// A node that was planned to run and did not finish: it needs a failed node's output, or the
// run was interrupted / failed fast. `reason` says which ("needs the output of failed node 'fit'").
struct CancelledNode {
  std::string node, type, reason;
};

struct RunResult {
  // Failed: at least one node failed (whatever else happened); Cancelled: interrupted, no failure.
  enum class Status { Ok, Failed, Cancelled };
  Status status = Status::Ok;
  // Summary for one-line displays: the failure's str() when one node failed, "N nodes failed:
  // <str>; <str>" when several, "cancelled" when interrupted; empty when ok.
  std::string error;
  std::vector<NodeFailure> failures;         // in topological order
  std::vector<CancelledNode> cancelled;      // in topological order
  // Requested graph outputs that were not produced (their node failed or was cancelled): name ->
  // why. Every other requested output is in `outputs`, also when the run failed.
  std::map<std::string, std::string> missing_outputs;
  double seconds = 0;
  std::vector<NodeRecord> nodes;              // topological order; only nodes that took part
  std::map<std::string, double> metrics;      // "<node>.<metric>"
  std::map<std::string, ValuePtr> outputs;    // graph output name -> value (requested ones)
  std::vector<std::string> warnings;
  std::vector<std::string> verify_mismatches; // --verify: nodes whose cached result differs
  bool ok() const { return status == Status::Ok; }
  size_t count(NodeStatus s) const;
  const NodeRecord* find(std::string_view id) const;
};

struct LogEvent {
  LogLevel level;
  std::string node;  // empty for engine messages
  std::string message;
};

struct RunOptions {
  std::vector<std::string> outputs;   // graph output names to compute; empty = all
  Cache* cache = nullptr;             // nullptr: nothing is cached (like --no-cache)
  bool verify = false;                // recompute cached nodes and compare content hashes
  int threads = 0;                    // 0 = all cores
  bool progress = false;              // per-node lines on stderr while running
  bool fail_fast = false;             // the first failure cancels the whole run (else only its dependants)
  std::atomic<bool>* cancel = nullptr;  // set from outside to cancel (also see interrupt_flag())
  std::function<void(const LogEvent&)> log;  // default: warnings to stderr, info when progress
  // A disk-cached node that another process is computing on the same cache is waited for and
  // read, not computed twice (cache_lock.h); these bound the wait.
  CacheLockOptions cache_lock;
};

// Throws GraphValidationError for unknown output names; node failures are in the result.
RunResult run_graph(const Graph& graph, const Registry& registry, const RunOptions& options);

// The cache key of every node of the graph (by id), computed without running anything.
std::map<std::string, Hash128> compute_keys(const Graph& graph);

// Interrupts: the handler sets interrupt_flag(), which every run polls. It handles SIGINT
// (Ctrl-C) and SIGTERM (scancel, a batch system's time limit, a shutdown), so that a stopped
// run ends cancelled with its cache entries and locks in order and its report written.
std::atomic<bool>& interrupt_flag();
void install_sigint_handler();

// Writes the graph outputs of a result under dir: a FileSet's files at their relative paths,
// a Json, Number or Text as <name>.json; other types are not written. Each file is written to a
// temporary name and renamed. Returns the paths written; throws std::runtime_error on I/O errors.
std::vector<std::filesystem::path> write_outputs(const RunResult& result, const std::filesystem::path& dir);

}  // namespace iif
