// `iif sweep --slurm` and `iif sweep --collect` (see sweep_slurm.h).
#include "sweep_slurm.h"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <set>

#include "iif/cache.h"

namespace iif::cli {
namespace fs = std::filesystem;

fs::path variant_task_dir(const fs::path& out, size_t index) { return out / "tasks" / std::to_string(index); }

namespace {

std::vector<size_t> all_or(const std::vector<size_t>& only, size_t n) {
  if (!only.empty()) return only;
  std::vector<size_t> all(n);
  for (size_t i = 0; i < n; ++i) all[i] = i;
  return all;
}

bool has_ok_result(const fs::path& out, size_t k, const SweepVariant& v) {
  auto row = read_variant_result(variant_task_dir(out, k), v);
  return row && row->result.ok();
}

// "logs/3-17.out: slurmstepd: error: *** JOB 17 ON n1 CANCELLED ***": the newest log of task k
// and its last line, or that no task k ever started.
std::string last_log_line(const fs::path& out, size_t k) {
  std::error_code ec;
  fs::path newest;
  fs::file_time_type newest_time{};
  const std::string prefix = std::to_string(k) + "-";
  for (fs::directory_iterator it(out / "logs", ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0 || it->path().extension() != ".out") continue;
    auto t = it->last_write_time(ec);
    if (newest.empty() || t > newest_time) newest = it->path(), newest_time = t;
  }
  if (newest.empty()) return "no task log: the task never started";
  std::ifstream in(newest);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return fs::relative(newest, out).string() + (last.empty() ? " (empty)" : ": " + last);
}

// The job ids of every earlier submission into this folder (DIR/slurm/jobs.tsv).
std::vector<std::string> submitted_jobs(const fs::path& out) {
  std::vector<std::string> ids;
  std::ifstream in(out / "slurm" / "jobs.tsv");
  for (std::string line; std::getline(in, line);)
    if (auto id = line.substr(0, line.find('\t')); !id.empty()) ids.push_back(id);
  return ids;
}

// The variants of earlier submissions that are still pending or running: never submitted twice.
std::set<size_t> still_queued(const fs::path& out) {
  const auto jobs = submitted_jobs(out);
  if (jobs.empty()) return {};
  return queued_array_tasks(jobs).value_or(std::set<size_t>{});
}

}  // namespace

int submit_sweep_array(const Sweep& sweep, const fs::path& out_arg, const std::vector<size_t>& only,
                       const SweepTaskArgs& task, SlurmRequest request, const std::string& title) {
  const fs::path out = fs::absolute(out_arg).lexically_normal();
  std::vector<size_t> todo, done, queued;
  const std::set<size_t> in_queue = still_queued(out);
  for (size_t k : all_or(only, sweep.variants.size())) {
    if (has_ok_result(out, k, sweep.variants[k]))
      done.push_back(k);
    else
      (in_queue.count(k) ? queued : todo).push_back(k);
  }
  if (!queued.empty())
    std::printf("%zu variant(s) still pending or running from an earlier submission, not submitted again: %s\n",
                queued.size(), slurm_array_spec(queued).c_str());
  if (todo.empty()) {
    std::printf("every variant already has a result under %s/tasks or is queued; nothing submitted\n", out.c_str());
    if (request.wait)
      for (const auto& id : submitted_jobs(out)) wait_for_job(id);
    return queued.empty() || request.wait ? collect_sweep(sweep, out, title) : kExitOk;
  }
  fs::create_directories(out / "logs");
  fs::create_directories(out / "slurm");

  SlurmArrayJob& job = request.job;
  job.job_name = "iif-sweep-" + sweep.file.stem().string();
  for (char& c : job.job_name)
    if (c == ' ' || c == '\t') c = '_';
  job.tasks = todo;
  job.log_dir = out / "logs";
  job.workdir = out;
  const fs::path cache = task.cache ? fs::absolute(*task.cache) : default_cache_dir();
  job.command = {self_executable().string(), "sweep", fs::absolute(sweep.file).string(), "--variant", "{task}",
                 "--out", (out / "tasks" / "{task}").string()};
  if (task.no_cache) {
    job.command.push_back("--no-cache");
  } else {
    job.command.push_back("--cache");
    job.command.push_back(fs::absolute(cache).string());
  }
  const int threads = job.cpus > 0 ? job.cpus : task.threads;
  if (threads > 0) job.command.insert(job.command.end(), {"--threads", std::to_string(threads)});
  if (task.fail_fast) job.command.push_back("--fail-fast");
  for (const auto& f : task.set_files) job.command.insert(job.command.end(), {"--set-file", fs::absolute(f).string()});
  for (const auto& s : task.sets) job.command.insert(job.command.end(), {"--set", s});
  for (const auto& p : task.plugins) job.command.insert(job.command.end(), {"--plugin", fs::absolute(p).string()});

  const fs::path script = out / "slurm" / "array.sbatch";
  {
    std::ofstream f(script);
    f << sbatch_array_script(job);
    if (!f) throw std::runtime_error("cannot write " + script.string());
  }
  const std::string id = sbatch_submit(script);
  {
    std::ofstream log(out / "slurm" / "jobs.tsv", std::ios::app);
    log << id << "\t" << slurm_array_spec(todo, job.max_parallel) << "\t" << std::time(nullptr) << "\n";
  }
  std::printf("submitted job %s: %zu variant(s) as array %s%s\n", id.c_str(), todo.size(),
              slurm_array_spec(todo, job.max_parallel).c_str(),
              done.empty() ? "" : (" (" + std::to_string(done.size()) + " already have a result)").c_str());
  std::printf("logs: %s/logs/<variant>-%s.out; collect: iif sweep %s --collect --out %s\n", out.c_str(), id.c_str(),
              sweep.file.c_str(), out.c_str());
  std::fflush(stdout);
  if (!request.wait) return kExitOk;
  wait_for_job(id);
  std::printf("job %s ended\n", id.c_str());
  for (const auto& earlier : submitted_jobs(out))  // variants of an earlier array still running
    if (!queued.empty() && earlier != id) wait_for_job(earlier);
  return collect_sweep(sweep, out, title);
}

int collect_sweep(const Sweep& sweep, const fs::path& out, const std::string& title) {
  // A local sweep's folder has neither: collecting there would replace its table by "missing" rows.
  std::error_code ec;
  if (!fs::exists(out / "slurm", ec) && !fs::exists(out / "tasks", ec)) {
    std::fprintf(stderr, "iif sweep: %s has no slurm/ or tasks/ folder: nothing was submitted there with --slurm\n",
                 out.c_str());
    return kExitUsage;
  }
  std::vector<SweepRow> rows;
  size_t ok = 0, failed = 0, cancelled = 0, missing = 0;
  std::optional<std::set<size_t>> queued;  // asked of squeue once, when a variant has no result
  for (size_t k = 0; k < sweep.variants.size(); ++k) {
    const SweepVariant& v = sweep.variants[k];
    std::string why;
    if (auto row = read_variant_result(variant_task_dir(out, k), v, &why)) {
      if (row->result.ok()) {
        ++ok;
      } else {
        ++(row->result.status == RunResult::Status::Failed ? failed : cancelled);
        std::printf("[%zu] %-40s %s  %s\n", k, v.name.c_str(), row->result.status == RunResult::Status::Failed ? "FAILED" : "cancelled",
                    row->result.error.c_str());
      }
      rows.push_back(std::move(*row));
      continue;
    }
    ++missing;
    if (!queued) queued = still_queued(out);
    SweepRow row{v.name, v.overrides, {}, queued->count(k) ? "still pending or running" : last_log_line(out, k)};
    row.result.status = RunResult::Status::Cancelled;
    std::printf("[%zu] %-40s missing  %s\n", k, v.name.c_str(), row.missing.c_str());
    rows.push_back(std::move(row));
  }
  write_sweep_results(rows, out, title);
  std::printf(
      "collected %zu variant(s): %zu ok, %zu failed, %zu cancelled, %zu missing; wrote %s/results.md, results.csv, "
      "results.json\n",
      rows.size(), ok, failed, cancelled, missing, out.c_str());
  return ok == rows.size() ? kExitOk : kExitFailed;
}

}  // namespace iif::cli
