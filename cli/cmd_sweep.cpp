// `iif sweep FILE --out DIR`: every variant in one process against one cache; with --slurm, one
// Slurm array task per variant, and --collect to tabulate them (sweep_slurm.h).
#include <unistd.h>

#include <cstdio>

#include "command.h"
#include "iif/cache.h"
#include "iif/report.h"
#include "iif/sweep.h"
#include "run_graph_file.h"
#include "sweep_slurm.h"

namespace iif::cli {

const std::set<std::string>& sweep_flags() {
  static const std::set<std::string> f = [] {
    std::set<std::string> f{"--no-cache", "--list", "--fail-fast", "--collect"};
    f.insert(kSlurmFlags.begin(), kSlurmFlags.end());
    return f;
  }();
  return f;
}
const std::set<std::string>& sweep_options() {
  static const std::set<std::string> o = [] {
    std::set<std::string> o{"--out", "--cache", "--threads", "--plugin", "--set-file", "--set", "--variant"};
    o.insert(kSlurmOptions.begin(), kSlurmOptions.end());
    return o;
  }();
  return o;
}

namespace {

int sweep_main(const std::vector<std::string>& argv) {
  // First, so that a Slurm task stopped (SIGTERM) while it loads still ends with a cancelled
  // result rather than none; --wait polls the flag too.
  install_sigint_handler();
  auto p = parse_args(argv, sweep_flags(), sweep_options());
  if (p.positionals.size() != 1) throw UsageError("expected one SWEEP file");
  std::vector<std::filesystem::path> plugins;
  for (const auto& v : p.values("--plugin")) plugins.emplace_back(v);
  std::vector<Override> extra;  // after every override of the sweep file: --set-file, then --set
  try {
    const auto files = p.values("--set-file");
    extra = command_line_overrides({files.begin(), files.end()}, p.values("--set"));
  } catch (const UsageError&) {
    throw;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iif sweep: %s\n", e.what());
    return kExitUsage;
  }
  Registry registry;
  try {
    registry = make_registry(plugins);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iif sweep: %s\n", e.what());
    return kExitUsage;
  }
  Sweep sweep;
  try {
    sweep = load_sweep(p.positionals[0], registry, extra);
  } catch (const GraphValidationError& e) {
    std::fprintf(stderr, "%s: invalid sweep:\n", p.positionals[0].c_str());
    for (const auto& err : e.errors()) std::fprintf(stderr, "  %s\n", err.str().c_str());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iif sweep: %s\n", e.what());
    return kExitUsage;
  }
  if (p.has("--list")) {
    for (size_t i = 0; i < sweep.variants.size(); ++i) std::printf("%zu\t%s\n", i, sweep.variants[i].name.c_str());
    return kExitOk;
  }
  auto out = p.value("--out");
  if (!out) throw UsageError("--out DIR is required");
  const std::string title = "Sweep " + std::filesystem::path(p.positionals[0]).filename().string();
  if (p.has("--collect") && p.has("--slurm")) throw UsageError("--collect and --slurm: one at a time");
  if (p.has("--wait") && !p.has("--slurm")) throw UsageError("--wait goes with --slurm");
  for (const auto& o : kSlurmOptions)
    if (!p.values(o).empty() && !p.has("--slurm")) throw UsageError(o + " goes with --slurm");
  if (p.has("--collect")) return collect_sweep(sweep, *out, title);

  SweepOptions options;
  for (const auto& v : p.values("--variant")) {
    size_t index = sweep.variants.size();
    for (size_t i = 0; i < sweep.variants.size(); ++i)
      if (sweep.variants[i].name == v || std::to_string(i) == v) index = i;
    if (index == sweep.variants.size()) throw UsageError("--variant: no variant '" + v + "' (see --list)");
    options.only.push_back(index);
  }
  if (p.has("--slurm")) {
    SweepTaskArgs task;
    if (auto c = p.value("--cache")) task.cache = *c;
    task.no_cache = p.has("--no-cache");
    task.fail_fast = p.has("--fail-fast");
    if (auto t = p.value("--threads")) task.threads = parse_int("--threads", *t);
    for (const auto& f : p.values("--set-file")) task.set_files.emplace_back(f);
    task.sets = p.values("--set");
    task.plugins = plugins;
    try {
      return submit_sweep_array(sweep, *out, options.only, task, slurm_request_from(p), title);
    } catch (const UsageError&) {
      throw;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "iif sweep: %s\n", e.what());
      return kExitFailed;
    }
  }
  std::optional<Cache> cache;
  if (p.has("--no-cache"))
    cache.emplace();  // memory only: variants still share upstream results within this process
  else
    cache.emplace(p.value("--cache") ? std::filesystem::path(*p.value("--cache")) : default_cache_dir());
  options.cache = &*cache;
  if (auto t = p.value("--threads")) options.threads = parse_int("--threads", *t);
  options.progress = ::isatty(STDERR_FILENO) != 0;
  options.fail_fast = p.has("--fail-fast");
  options.on_variant = [](size_t i, const SweepVariant& v, const RunResult& r) {
    std::printf("[%zu] %-40s %-9s %8.3f s  %zu ran, %zu cached%s%s\n", i, v.name.c_str(),
                r.ok() ? "ok" : (r.status == RunResult::Status::Failed ? "FAILED" : "cancelled"), r.seconds,
                r.count(NodeStatus::Ran), r.count(NodeStatus::Cached), r.error.empty() ? "" : "  ", r.error.c_str());
    std::fflush(stdout);
  };
  auto rows = run_sweep(sweep, registry, options);
  write_sweep_results(rows, *out, title);
  std::printf("wrote %s/results.md, results.csv, results.json\n", out->c_str());
  for (const auto& r : rows)
    if (!r.result.ok()) return kExitFailed;
  return rows.size() == (options.only.empty() ? sweep.variants.size() : options.only.size()) ? kExitOk : kExitFailed;
}

}  // namespace
}  // namespace iif::cli

IIF_CLI_COMMAND("sweep", "run the variants of a sweep file and tabulate them",
                "usage: iif sweep SWEEP --out DIR [--cache DIR] [--no-cache] [--threads N] [--set-file FILE]...\n"
                "                 [--set KEY=VALUE]... [--fail-fast]\n"
                "                 [--plugin PATH]... [--variant NAME|INDEX]... [--list]\n"
                "       iif sweep SWEEP --slurm --out DIR [--partition P] [--time T] [--mem M] [--cpus N]\n"
                "                 [--max-parallel N] [--sbatch-arg ARG]... [--wait] [the options above]\n"
                "       iif sweep SWEEP --collect --out DIR\n\n"
                "Runs every variant of SWEEP (docs/graph-format.md, \"Sweeps\") in one process against one\n"
                "cache, so nodes shared by variants run once, and writes DIR/results.md, results.csv,\n"
                "results.json (one row per variant: overrides, status, seconds, compute seconds, per-node\n"
                "seconds, every metric) and DIR/variants/<k>-<name>.report.json.\n"
                "--set-file and --set apply to every variant, after the sweep file's own overrides.\n"
                "--list prints the variants; --variant runs only the named ones (e.g. one per job of a\n"
                "Slurm array, sharing --cache on a shared file system). --no-cache keeps only the in-memory\n"
                "cache. A failing node cancels only its dependants within its variant (the variant's other\n"
                "nodes still run and are cached) and the sweep goes on with the next variant; --fail-fast\n"
                "stops a variant at its first failure instead.\n"
                "--slurm submits the variants as one Slurm job array instead (one task per variant, each\n"
                "`iif sweep SWEEP --variant K --out DIR/tasks/K` on the shared --cache, logs in DIR/logs/),\n"
                "skipping variants that already have an ok result, and prints the job id; --collect then\n"
                "writes DIR/results.* exactly as a local sweep would, a variant without a result being a\n"
                "\"missing\" row. docs/cluster.md.\n" IIF_SLURM_OPTIONS_HELP
                "Exit codes: 0 all variants ok, 1 a variant failed, 2 invalid sweep or usage.",
                iif::cli::sweep_main);
