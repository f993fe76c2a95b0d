// `iif batch GRAPH SCENE... --out DIR`: one graph over many scene folders. The batch is written
// as a sweep (DIR/<graph>.batch.json, one variant per scene; scene_batch.h) and handed to
// `iif sweep`, so it runs locally, as a Slurm array (--slurm) or is collected (--collect) with
// the sweep's cache sharing, table, re-submission and collect step.
#include <cstdio>
#include <fstream>

#include "command.h"
#include "iif/graph.h"
#include "scene_batch.h"
#include "sweep_slurm.h"

namespace iif::cli {
namespace {
namespace fs = std::filesystem;

// The batch file an earlier `iif batch ... --out DIR` wrote, for --collect without GRAPH.
fs::path existing_batch_file(const fs::path& out) {
  std::vector<fs::path> found;
  std::error_code ec;
  for (fs::directory_iterator it(out, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() > 11 && name.compare(name.size() - 11, 11, ".batch.json") == 0) found.push_back(it->path());
  }
  if (found.size() != 1)
    throw UsageError(out.string() + " holds " + (found.empty() ? "no" : "several") +
                     " *.batch.json: give GRAPH and the scenes again");
  return found[0];
}

int batch_main(const std::vector<std::string>& argv) {
  std::set<std::string> options = sweep_options();
  options.insert("--scenes");
  options.erase("--variant");  // a batch's variants are its scenes: pick them by listing them
  auto p = parse_args(argv, sweep_flags(), options);
  auto out_arg = p.value("--out");
  if (!out_arg) throw UsageError("--out DIR is required");
  const fs::path out = fs::absolute(*out_arg).lexically_normal();
  for (const auto& s : p.values("--set"))
    if (s.rfind("scene=", 0) == 0) throw UsageError("--set " + s + ": the scenes are the batch's rows (give folders)");

  fs::path batch_file;
  if (p.positionals.empty() && p.has("--collect")) {
    batch_file = existing_batch_file(out);
  } else {
    if (p.positionals.empty()) throw UsageError("expected GRAPH and scene folders");
    const fs::path graph = p.positionals[0];
    std::vector<fs::path> scenes(p.positionals.begin() + 1, p.positionals.end());
    nlohmann::json doc;
    try {
      if (read_json_file(graph).contains("base"))
        throw UsageError(graph.string() + " is a sweep file: a batch runs one graph (`iif sweep --set scene=DIR` per scene)");
      for (const auto& list : p.values("--scenes"))
        for (auto& s : read_scene_list(list)) scenes.push_back(std::move(s));
      doc = scene_batch_sweep(graph, scenes);
    } catch (const UsageError&) {
      throw;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "iif batch: %s\n", e.what());
      return kExitUsage;
    }
    batch_file = out / (graph.stem().string() + ".batch.json");
    // Task k of an earlier submission is scene k of this file: another list under the same DIR
    // would mix results of different scenes (read_variant_result checks names, not folders).
    std::error_code ec;
    if (fs::exists(batch_file, ec) && read_json_file(batch_file) != doc) {
      std::fprintf(stderr,
                   "iif batch: %s is a batch of other scenes or another graph; use another --out, or remove it "
                   "(and DIR/tasks) to start over\n",
                   batch_file.c_str());
      return kExitUsage;
    }
    fs::create_directories(out);
    std::ofstream f(batch_file);
    f << doc.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "iif batch: cannot write %s\n", batch_file.c_str());
      return kExitFailed;
    }
  }

  // The same command line, as `iif sweep BATCH_FILE`.
  std::vector<std::string> args{batch_file.string()};
  for (const auto& f : p.flags) args.push_back(f);
  for (const auto& [name, values] : p.options) {
    if (name == "--scenes" || name == "--out") continue;
    for (const auto& v : values) args.insert(args.end(), {name, v});
  }
  args.insert(args.end(), {"--out", out.string()});
  return dispatch("sweep", args);
}

}  // namespace
}  // namespace iif::cli

IIF_CLI_COMMAND("batch", "run a graph over many scene folders and tabulate them (locally or on Slurm)",
                "usage: iif batch GRAPH [SCENE_DIR]... [--scenes FILE]... --out DIR [iif sweep options]\n"
                "       iif batch [GRAPH SCENE_DIR...] --collect --out DIR\n\n"
                "Runs GRAPH once per scene folder (`--set scene=DIR`), as a sweep with one variant per\n"
                "scene: DIR/<graph>.batch.json is that sweep, and every option of `iif sweep` applies\n"
                "(--cache, --threads, --set, --set-file, --fail-fast, --list, --slurm and its resources,\n"
                "--wait, --collect). The table DIR/results.{md,csv,json} has one row per scene, named\n"
                "after its folder. --scenes FILE lists folders one a line (relative to FILE; '#'\n"
                "comments), e.g. the benchmark family's rooms (docs/benchmark-family.md). A second\n"
                "`iif batch ... --slurm` with the same scenes submits only scenes without a result.\n"
                "docs/cluster.md.\n"
                "Exit codes: 0 every scene ok, 1 a scene failed or has no result, 2 invalid input or usage.",
                iif::cli::batch_main);
