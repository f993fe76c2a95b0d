// Sweeps: one base graph, many variants (parameter grids, node swaps, named variants), all run
// in one process against one memory + disk cache, so that shared upstream nodes run once.
//
//   {"base": "../fusion.json",                       // relative to the sweep file
//    "set": {"scene": "${sweep_dir}/scene"},          // common overrides (like --set)
//    "grid": {"ngp.epochs": [1, 2, 5]},               // cartesian product of override values
//    "swaps": {"fuse": [{"type": "fusion.per_object_mean"}, {"type": "fusion.ngp", "params": {}}]},
//    "variants": [{"name": "full", "set": {...}, "swap": {"fuse": {...}}}],   // explicit extras
//    "outputs": ["metrics"]}                           // optional subset of the graph outputs
//
// The grid and the swaps multiply; explicit variants are added after them. A swap replaces a
// node's type and parameters and keeps its id and its input wiring (ports the new type does not
// have are dropped; "inputs" in the swap overrides ports). See docs/graph-format.md.
#pragma once
#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "iif/executor.h"
#include "iif/graph.h"

namespace iif {

struct SweepVariant {
  std::string name;
  std::vector<Override> sets;                         // common, then grid / variant overrides
  nlohmann::json swaps = nlohmann::json::object();    // node id -> {"type", "params", "inputs"}
  nlohmann::json overrides = nlohmann::json::object();  // what differs, for the table: key -> value
};

struct Sweep {
  std::filesystem::path file;       // the sweep file
  std::filesystem::path base_file;  // the base graph
  nlohmann::json base_doc;
  std::vector<SweepVariant> variants;
  std::vector<std::string> outputs;  // empty = all graph outputs
};

// Parses a sweep file and validates every variant's graph; throws GraphValidationError listing
// all problems ("variants[2] (ngp.epochs=5): nodes[3].params...").
Sweep load_sweep(const std::filesystem::path& file, const Registry& registry,
                 const std::vector<Override>& extra_sets = {});
Sweep parse_sweep(const nlohmann::json& doc, const std::filesystem::path& file, const Registry& registry,
                  const std::vector<Override>& extra_sets = {});
Graph build_variant_graph(const Sweep& sweep, const SweepVariant& variant, const Registry& registry);

struct SweepRow {
  std::string variant;
  nlohmann::json overrides;
  RunResult result;
  // Non-empty for a variant that has no result (a Slurm task that never ran, was cancelled or
  // died before writing one): why. Its status in the table is "missing" and this is its error.
  std::string missing;
};

struct SweepOptions {
  Cache* cache = nullptr;
  int threads = 0;
  bool progress = false;
  std::atomic<bool>* cancel = nullptr;
  bool fail_fast = false;    // RunOptions::fail_fast for every variant
  std::vector<size_t> only;  // indices of variants to run; empty = all
  std::function<void(size_t index, const SweepVariant&, const RunResult&)> on_variant;  // after each
  std::function<void(const LogEvent&)> log;
};

std::vector<SweepRow> run_sweep(const Sweep& sweep, const Registry& registry, const SweepOptions& options);

// The table: one row per variant with its overrides, status, wall seconds in this sweep,
// compute seconds (what the variant costs from a cold cache: the sum of its nodes' compute
// times), per-node compute seconds, and every published metric.
nlohmann::json sweep_results_json(const std::vector<SweepRow>& rows);
std::string sweep_results_csv(const std::vector<SweepRow>& rows);
std::string sweep_results_markdown(const std::vector<SweepRow>& rows, const std::string& title = "Sweep results");
// results.md, results.csv, results.json and variants/<k>-<name>.report.json under dir (a
// missing row has no report).
void write_sweep_results(const std::vector<SweepRow>& rows, const std::filesystem::path& dir,
                         const std::string& title = "Sweep results");

// A variant run on its own (`iif sweep FILE --variant K --out DIR`, one Slurm array task): its
// row read back from DIR/results.json and the report beside it, exactly as the task's process
// had it. nullopt when DIR holds no result for `variant` (absent, half-written or another
// variant's), with *why saying which.
std::optional<SweepRow> read_variant_result(const std::filesystem::path& dir, const SweepVariant& variant,
                                            std::string* why = nullptr);

}  // namespace iif
