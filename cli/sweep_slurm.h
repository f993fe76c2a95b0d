// A sweep as a Slurm job array, and the step that gathers its tasks' results into the table a
// local `iif sweep` writes. Layout under the sweep's --out DIR (docs/cluster.md):
//
//   DIR/slurm/array.sbatch   the last script submitted; DIR/slurm/jobs.tsv: every submission
//   DIR/tasks/<k>/           variant k's own `iif sweep --variant k` output (results.json, report)
//   DIR/logs/<k>-<job>.out   the task's stdout and stderr
//   DIR/results.{md,csv,json}, DIR/variants/   written by the collect step
#pragma once
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "iif/sweep.h"
#include "slurm_submit.h"

namespace iif::cli {

// What `iif sweep` accepts (flags, options taking a value), for commands that forward to it.
const std::set<std::string>& sweep_flags();
const std::set<std::string>& sweep_options();

// The options of the submitting command line that every task repeats (absolute paths, since a
// task starts in DIR).
struct SweepTaskArgs {
  std::optional<std::filesystem::path> cache;  // default_cache_dir() when unset (and not no_cache)
  bool no_cache = false;
  bool fail_fast = false;
  int threads = 0;
  std::vector<std::filesystem::path> set_files, plugins;
  std::vector<std::string> sets;
};

std::filesystem::path variant_task_dir(const std::filesystem::path& out, size_t index);

// Submits, as one array (index = variant index), the variants of `only` (all when empty) that
// have no ok result under DIR/tasks yet; prints the job id. With request.wait, waits for the
// array and collects. Returns an exit code (0 submitted, or with --wait: every variant ok).
int submit_sweep_array(const Sweep& sweep, const std::filesystem::path& out, const std::vector<size_t>& only,
                       const SweepTaskArgs& task, SlurmRequest request, const std::string& title);

// Reads every variant's task result and writes DIR/results.* like a local sweep (same rows in the
// same order); a variant without one is a "missing" row naming its last log line. Prints a
// line per variant that is not ok. Returns 0 when every variant is ok, else 1; 2 (nothing
// written) when DIR was never a --slurm folder.
int collect_sweep(const Sweep& sweep, const std::filesystem::path& out, const std::string& title);

}  // namespace iif::cli
