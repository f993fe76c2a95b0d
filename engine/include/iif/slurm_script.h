// Slurm job arrays as text: the sbatch script that runs one command per array task (a sweep's
// variants, a batch's scenes). Pure functions, so the script is tested without a cluster; the
// cli submits it (cli/slurm_submit.h). docs/cluster.md describes the layout a sweep uses.
#pragma once
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace iif {

struct SlurmArrayJob {
  std::string job_name;                 // --job-name
  std::vector<size_t> tasks;            // array indices to run (a subset on re-submission)
  std::filesystem::path log_dir;        // task logs: <log_dir>/<index>-<job id>.out (stdout and stderr)
  std::filesystem::path workdir;        // --chdir
  std::string partition, time, mem;     // --partition, --time, --mem; empty: the cluster's default
  int cpus = 0;                         // --cpus-per-task; 0: the cluster's default
  int max_parallel = 0;                 // --array=...%N; 0: no limit
  std::vector<std::string> sbatch_args; // extra #SBATCH lines, verbatim ("--account=abc", "--qos=low")
  // The argv every task runs (exec'd, so scancel's signals reach it). An argument equal to or
  // containing "{task}" gets the task's array index ($SLURM_ARRAY_TASK_ID) in its place.
  std::vector<std::string> command;
};

// "0-3,5,7-9" (sorted, duplicates dropped), then "%N" when max_parallel > 0. Throws
// std::invalid_argument for an empty list.
std::string slurm_array_spec(std::vector<size_t> tasks, int max_parallel = 0);

// One shell word: 'text' with embedded quotes escaped; bare when only safe characters.
std::string shell_quote(std::string_view text);

// The whole script (#!/bin/bash, #SBATCH lines, a line naming the task on stderr, exec of the
// command). Throws std::invalid_argument when there are no tasks or no command.
std::string sbatch_array_script(const SlurmArrayJob& job);

}  // namespace iif
