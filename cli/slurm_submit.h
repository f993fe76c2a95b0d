// Handing job arrays to Slurm: the options every --slurm command takes, sbatch, and waiting for
// an array to end. The script itself is iif::sbatch_array_script (engine, unit-tested).
#pragma once
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "command.h"
#include "iif/slurm_script.h"

namespace iif::cli {

// --slurm, --wait and the resource options, for parse_args.
extern const std::set<std::string> kSlurmFlags;
extern const std::set<std::string> kSlurmOptions;
// For a command's help text (a string literal, so that it concatenates).
#define IIF_SLURM_OPTIONS_HELP                                                                      \
  "Slurm (--slurm; docs/cluster.md): --partition P, --time T (e.g. 2:00:00), --mem M (e.g. 16G),\n" \
  "--cpus N (per task; also the task's --threads), --max-parallel N (tasks running at once),\n"     \
  "--sbatch-arg ARG (an extra #SBATCH line, repeatable), --wait (block until the array ends, then\n" \
  "collect). SLURM_CONF and sbatch's SBATCH_* variables apply as for sbatch itself.\n"

struct SlurmRequest {
  SlurmArrayJob job;  // resources from the command line; tasks, logs and command are the caller's
  bool wait = false;
};
// Throws UsageError for a malformed --cpus / --max-parallel.
SlurmRequest slurm_request_from(const ParsedArgs& args);

// `sbatch --parsable SCRIPT`; returns the job id. Throws std::runtime_error with sbatch's message
// (or that sbatch is not installed / SLURM_CONF names no running cluster).
std::string sbatch_submit(const std::filesystem::path& script);
// Blocks until no task of the job is pending or running (polls squeue every 2 s). Throws
// std::runtime_error when interrupted (Ctrl-C: the job keeps running).
void wait_for_job(const std::string& job_id);
// The array indices of the jobs' tasks that are still pending or running (`squeue -r`); a job
// the controller no longer knows has ended. nullopt when squeue cannot be asked (not installed,
// no controller): then nobody knows.
std::optional<std::set<size_t>> queued_array_tasks(const std::vector<std::string>& job_ids);

// This program's absolute path, for the command an array task runs: on a cluster it must be on
// the shared file system too (docs/cluster.md).
std::filesystem::path self_executable();

}  // namespace iif::cli
