// sbatch / squeue from the iif program (see slurm_submit.h).
#include "slurm_submit.h"

#include "iif/executor.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace iif::cli {

const std::set<std::string> kSlurmFlags = {"--slurm", "--wait"};
const std::set<std::string> kSlurmOptions = {"--partition", "--time", "--mem", "--cpus", "--max-parallel", "--sbatch-arg"};

SlurmRequest slurm_request_from(const ParsedArgs& p) {
  SlurmRequest r;
  if (auto v = p.value("--partition")) r.job.partition = *v;
  if (auto v = p.value("--time")) r.job.time = *v;
  if (auto v = p.value("--mem")) r.job.mem = *v;
  if (auto v = p.value("--cpus")) r.job.cpus = parse_int("--cpus", *v);
  if (auto v = p.value("--max-parallel")) r.job.max_parallel = parse_int("--max-parallel", *v);
  if (r.job.cpus < 0 || r.job.max_parallel < 0) throw UsageError("--cpus and --max-parallel take a count >= 1");
  r.job.sbatch_args = p.values("--sbatch-arg");
  r.wait = p.has("--wait");
  return r;
}

namespace {
struct Captured {
  int status = -1;  // exit status, or -1 when the program could not be started
  std::string out;  // stdout and stderr
};
Captured capture(const std::string& command_line) {
  Captured c;
  FILE* f = ::popen((command_line + " 2>&1").c_str(), "r");
  if (!f) return c;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) c.out.append(buf, n);
  int st = ::pclose(f);
  c.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return c;
}
std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
  return s;
}
}  // namespace

std::string sbatch_submit(const std::filesystem::path& script) {
  Captured c = capture("sbatch --parsable " + shell_quote(script.string()));
  if (c.status == 127) throw std::runtime_error("sbatch not found: is Slurm installed here (docs/cluster.md)?");
  if (c.status != 0) throw std::runtime_error("sbatch failed: " + trimmed(c.out));
  // --parsable prints "<job id>" or "<job id>;<cluster>", possibly after warnings.
  std::string last = trimmed(c.out);
  if (auto nl = last.rfind('\n'); nl != std::string::npos) last = last.substr(nl + 1);
  std::string id = last.substr(0, last.find(';'));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch printed no job id: " + trimmed(c.out));
  return id;
}

void wait_for_job(const std::string& job_id) {
  for (int failures = 0;;) {
    if (interrupt_flag())
      throw std::runtime_error("interrupted while waiting; job " + job_id + " keeps running (scancel " + job_id +
                               " stops it); collect later with --collect");
    // Pending and running tasks only (squeue's default states); an array that ended lists nothing.
    Captured c = capture("squeue -h -o %i -j " + shell_quote(job_id));
    if (c.status == 0 && trimmed(c.out).empty()) return;
    if (c.status != 0) {
      // A job the controller already purged is "Invalid job id": it ended.
      if (c.out.find("Invalid job id") != std::string::npos) return;
      if (++failures >= 15) throw std::runtime_error("squeue keeps failing: " + trimmed(c.out));
    } else {
      failures = 0;
    }
    std::this_thread::sleep_for(std::chrono::seconds(2));
  }
}

std::optional<std::set<size_t>> queued_array_tasks(const std::vector<std::string>& job_ids) {
  std::set<size_t> queued;
  for (const auto& id : job_ids) {
    Captured c = capture("squeue -r -h -o %K -j " + shell_quote(id));
    if (c.status != 0) {
      if (c.out.find("Invalid job id") != std::string::npos) continue;  // purged: it ended
      return std::nullopt;
    }
    std::istringstream lines(c.out);
    for (std::string line; std::getline(lines, line);)
      if (!line.empty() && line.find_first_not_of("0123456789") == std::string::npos) queued.insert(std::stoul(line));
  }
  return queued;
}

std::filesystem::path self_executable() {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find this program's path (/proc/self/exe): " + ec.message());
  return p;
}

}  // namespace iif::cli
