// sbatch array scripts (see slurm_script.h).
#include "iif/slurm_script.h"

#include <algorithm>
#include <cctype>
#include <sstream>
#include <stdexcept>

namespace iif {

namespace {
// sbatch reads #SBATCH lines itself, without a shell: a value must be one plain word.
std::string sbatch_word(const std::string& what, const std::string& value) {
  if (value.find_first_of(" \t\n\r") != std::string::npos)
    throw std::invalid_argument(what + ": '" + value + "' contains white space, which an #SBATCH line cannot hold");
  return value;
}
}  // namespace

std::string slurm_array_spec(std::vector<size_t> tasks, int max_parallel) {
  if (tasks.empty()) throw std::invalid_argument("a job array needs at least one task");
  std::sort(tasks.begin(), tasks.end());
  tasks.erase(std::unique(tasks.begin(), tasks.end()), tasks.end());
  std::string spec;
  for (size_t i = 0; i < tasks.size();) {
    size_t j = i;
    while (j + 1 < tasks.size() && tasks[j + 1] == tasks[j] + 1) ++j;
    if (!spec.empty()) spec += ",";
    spec += std::to_string(tasks[i]);
    // Two appends rather than "-" + to_string(): GCC 12 warns falsely (-Wrestrict) on the latter.
    if (j > i) spec.append("-").append(std::to_string(tasks[j]));
    i = j + 1;
  }
  if (max_parallel > 0) spec.append("%").append(std::to_string(max_parallel));
  return spec;
}

std::string shell_quote(std::string_view text) {
  const bool safe = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::string_view("-_./=:,+@%").find(c) != std::string_view::npos;
  });
  if (safe) return std::string(text);
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

namespace {
// One argument with every "{task}" replaced by the array index, quoted for bash.
std::string task_word(const std::string& arg) {
  static const std::string kTask = "{task}";
  std::string out;
  size_t from = 0;
  for (size_t at; (at = arg.find(kTask, from)) != std::string::npos; from = at + kTask.size()) {
    if (at > from) out += shell_quote(arg.substr(from, at - from));
    out += "\"$SLURM_ARRAY_TASK_ID\"";
  }
  if (from < arg.size() || out.empty()) out += shell_quote(arg.substr(from));
  return out;
}
}  // namespace

std::string sbatch_array_script(const SlurmArrayJob& job) {
  if (job.command.empty()) throw std::invalid_argument("a job array needs a command");
  std::ostringstream s;
  s << "#!/bin/bash\n";
  s << "# Written by iif: one array task per index; " << job.tasks.size() << " task(s). docs/cluster.md\n";
  if (!job.job_name.empty()) s << "#SBATCH --job-name=" << sbatch_word("job name", job.job_name) << "\n";
  s << "#SBATCH --array=" << slurm_array_spec(job.tasks, job.max_parallel) << "\n";
  // %a: array index, %A: the array's job id, so a re-submission keeps the earlier logs.
  s << "#SBATCH --output=" << sbatch_word("log folder", job.log_dir.string()) << "/%a-%A.out\n";
  if (!job.workdir.empty()) s << "#SBATCH --chdir=" << sbatch_word("working folder", job.workdir.string()) << "\n";
  if (!job.partition.empty()) s << "#SBATCH --partition=" << sbatch_word("--partition", job.partition) << "\n";
  if (!job.time.empty()) s << "#SBATCH --time=" << sbatch_word("--time", job.time) << "\n";
  if (!job.mem.empty()) s << "#SBATCH --mem=" << sbatch_word("--mem", job.mem) << "\n";
  if (job.cpus > 0) s << "#SBATCH --cpus-per-task=" << job.cpus << "\n";
  for (const auto& a : job.sbatch_args) s << "#SBATCH " << sbatch_word("--sbatch-arg", a) << "\n";
  s << "set -eu\n";
  s << "echo \"iif: task $SLURM_ARRAY_TASK_ID of job ${SLURM_ARRAY_JOB_ID:-?} on $(hostname) at $(date -Is)\" >&2\n";
  s << "exec";
  for (const auto& a : job.command) s << " " << task_word(a);
  s << "\n";
  return s.str();
}

}  // namespace iif
