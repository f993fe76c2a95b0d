// `iif run` and `iif validate`.
#include <unistd.h>

#include <cstdio>

#include "command.h"
#include "iif/cache.h"
#include "iif/graph.h"
#include "iif/report.h"
#include "iif/sweep.h"
#include "run_graph_file.h"

namespace iif::cli {

const char* const kRunOptionsHelp =
    "  --set KEY=VALUE   set a variable (scene=DIR) or a node parameter (ngp.epochs=5); VALUE is\n"
    "                    parsed as JSON when it parses, else taken as a string; a node part with\n"
    "                    '*' is a pattern ('*lighting.spp=64' sets every matching node); repeatable\n"
    "  --set-file FILE   apply a set file, a JSON object of such overrides (graphs/sets/demo.json);\n"
    "                    repeatable; set files apply in order, then every --set (later wins)\n"
    "  --output NAME     compute only this graph output (repeatable; default: all)\n"
    "  --out DIR         write the outputs there (FileSets as files, Json/Number/Text as NAME.json)\n"
    "  --cache DIR       cache folder (default: $XDG_CACHE_HOME/iif or ~/.cache/iif)\n"
    "  --no-cache        neither read nor write the cache\n"
    "  --verify          recompute cached nodes and compare; reports nodes whose output changed\n"
    "                    without a version bump (exit code 1)\n"
    "  --report FILE     write the run report (JSON)\n"
    "  --threads N       worker threads (default: all cores)\n"
    "  --fail-fast       stop the whole run at the first failing node (default: cancel only the\n"
    "                    nodes that need its outputs; everything else runs and is cached)\n"
    "  --plugin PATH     load a plugin library, or every *.so in a folder (repeatable; also\n"
    "                    IIF_PLUGIN_PATH, ':'-separated)\n"
    "  --quiet           no table at the end\n";

RunArgs parse_run_args(const std::vector<std::string>& argv) {
  auto p = parse_args(argv, {"--no-cache", "--verify", "--quiet", "--fail-fast"},
                      {"--set", "--set-file", "--output", "--out", "--cache", "--report", "--threads", "--plugin"});
  if (p.positionals.size() != 1) throw UsageError("expected one GRAPH file");
  RunArgs a;
  a.graph = p.positionals[0];
  for (const auto& v : p.values("--set-file")) a.set_files.emplace_back(v);
  a.sets = p.values("--set");
  a.outputs = p.values("--output");
  if (auto v = p.value("--out")) a.out = *v;
  if (auto v = p.value("--cache")) a.cache = *v;
  if (auto v = p.value("--report")) a.report = *v;
  if (auto v = p.value("--threads")) {
    a.threads = parse_int("--threads", *v);
    if (a.threads < 1) throw UsageError("--threads: expected an integer >= 1");
  }
  for (const auto& v : p.values("--plugin")) a.plugins.emplace_back(v);
  a.no_cache = p.has("--no-cache");
  a.verify = p.has("--verify");
  a.quiet = p.has("--quiet");
  a.fail_fast = p.has("--fail-fast");
  if (a.no_cache && a.verify) throw UsageError("--verify needs the cache; drop --no-cache");
  return a;
}

Registry make_registry(const std::vector<std::filesystem::path>& plugins) {
  Registry r = Registry::with_builtins();
  r.load_plugins(plugins);
  // Once per command: a stale library stops only the graphs that need its node types (their
  // "unknown node type" error names it again, with the reason).
  for (const auto& f : r.failed_plugins())
    std::fprintf(stderr, "warning: %s (its node types are unavailable; going on without it)\n", f.message().c_str());
  return r;
}

std::vector<Override> command_line_overrides(const std::vector<std::filesystem::path>& set_files,
                                             const std::vector<std::string>& sets) {
  std::vector<Override> overrides;
  for (const auto& f : set_files)
    for (auto& o : read_set_file(f)) overrides.push_back(std::move(o));
  for (const auto& s : sets) {
    try {
      overrides.push_back(Override::parse(s));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--set: ") + e.what());
    }
  }
  return overrides;
}

int run_graph_file(const RunArgs& args, RunResult* result_out) {
  std::vector<Override> overrides;
  try {
    overrides = command_line_overrides(args.set_files, args.sets);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iif run: %s\n", e.what());
    return kExitUsage;
  }
  Registry registry;
  try {
    registry = make_registry(args.plugins);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iif run: %s\n", e.what());
    return kExitUsage;
  }
  Graph graph;
  try {
    graph = load_graph(args.graph, registry, overrides);
  } catch (const GraphValidationError& e) {
    std::fprintf(stderr, "%s: invalid graph:\n", args.graph.string().c_str());
    for (const auto& err : e.errors()) std::fprintf(stderr, "  %s\n", err.str().c_str());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iif run: %s\n", e.what());
    return kExitUsage;
  }

  std::optional<Cache> cache;
  if (!args.no_cache) cache.emplace(args.cache ? *args.cache : default_cache_dir());
  RunOptions options;
  options.outputs = args.outputs;
  options.cache = cache ? &*cache : nullptr;
  options.verify = args.verify;
  options.threads = args.threads;
  options.fail_fast = args.fail_fast;
  options.progress = ::isatty(STDERR_FILENO) != 0;
  install_sigint_handler();

  RunResult result;
  try {
    result = run_graph(graph, registry, options);
  } catch (const GraphValidationError& e) {
    for (const auto& err : e.errors()) std::fprintf(stderr, "iif run: %s\n", err.str().c_str());
    return kExitUsage;
  }
  int code = kExitOk;
  if (!args.quiet) std::printf("%s", summary_table(result).c_str());
  // Every failure, then what it cost: the cancelled nodes and the outputs not produced.
  for (const auto& f : result.failures) std::fprintf(stderr, "error: %s\n", f.str().c_str());
  if (result.status == RunResult::Status::Cancelled) std::fprintf(stderr, "cancelled\n");
  for (const auto& c : result.cancelled)
    std::fprintf(stderr, "cancelled: node '%s' (%s): %s\n", c.node.c_str(), c.type.c_str(), c.reason.c_str());
  for (const auto& [name, why] : result.missing_outputs)
    std::fprintf(stderr, "not produced: output '%s' (%s)\n", name.c_str(), why.c_str());
  if (!result.ok()) code = kExitFailed;
  for (const auto& m : result.verify_mismatches) {
    std::fprintf(stderr, "verify: %s\n", m.c_str());
    code = kExitFailed;
  }
  if (args.verify && result.ok() && result.verify_mismatches.empty())
    std::fprintf(stderr, "verify: every recomputed node matches its cache entry\n");
  try {
    if (args.report) write_report(result, *args.report);
    // The outputs that were produced are written also when other branches failed: a re-run
    // after the fix then only adds the missing ones.
    if (args.out && !result.outputs.empty()) {
      auto files = write_outputs(result, *args.out);
      if (!args.quiet)
        std::printf("wrote %zu file(s) under %s%s\n", files.size(), args.out->string().c_str(),
                    result.missing_outputs.empty() ? "" : " (outputs not produced are missing there)");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    code = kExitFailed;
  }
  if (result_out) *result_out = std::move(result);
  return code;
}

namespace {

int run_main(const std::vector<std::string>& argv) { return run_graph_file(parse_run_args(argv)); }

int validate_main(const std::vector<std::string>& argv) {
  auto p = parse_args(argv, {"--expand", "--keys"}, {"--set", "--set-file", "--plugin"});
  if (p.positionals.empty()) throw UsageError("expected at least one GRAPH file");
  const bool expand = p.has("--expand"), keys = p.has("--keys");
  std::vector<Override> overrides;
  try {
    const auto files = p.values("--set-file");
    overrides = command_line_overrides({files.begin(), files.end()}, p.values("--set"));
  } catch (const UsageError&) {
    throw;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iif validate: %s\n", e.what());
    return kExitUsage;
  }
  std::vector<std::filesystem::path> plugins;
  for (const auto& v : p.values("--plugin")) plugins.emplace_back(v);
  Registry registry = make_registry(plugins);
  int code = kExitOk;
  for (const auto& file : p.positionals) {
    try {
      nlohmann::json doc = read_json_file(file);
      if (doc.is_object() && doc.contains("base") && !doc.contains("nodes")) {  // a sweep file
        Sweep s = parse_sweep(doc, file, registry, overrides);
        std::printf("%s: ok (sweep of %zu variants)\n", file.c_str(), s.variants.size());
        continue;
      }
      if (expand) {  // the graph with its includes expanded: what one would write by hand
        std::vector<GraphError> errors;
        ExpandedGraph e = expand_includes(doc, std::filesystem::absolute(file).parent_path(), errors);
        if (!errors.empty()) throw GraphValidationError(std::move(errors));
        std::printf("%s\n", e.doc.dump(2).c_str());
        continue;
      }
      Graph g = load_graph(file, registry, overrides);
      std::printf("%s: ok (%zu nodes, %zu outputs)\n", file.c_str(), g.nodes.size(), g.outputs.size());
      if (keys)  // fingerprints read the scene's files: a key needs the scene that --set names
        for (const auto& [id, key] : compute_keys(g)) std::printf("%s %s %s\n", id.c_str(), g.find(id)->type.c_str(), key.hex().c_str());
    } catch (const GraphValidationError& e) {
      std::fprintf(stderr, "%s: invalid:\n", file.c_str());
      for (const auto& err : e.errors()) std::fprintf(stderr, "  %s\n", err.str().c_str());
      code = kExitUsage;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      code = kExitUsage;
    }
  }
  return code;
}

const std::string kRunHelp = std::string(
                                 "usage: iif run GRAPH [options]\n\n"
                                 "Runs a JSON graph (docs/graph-format.md): only the nodes the requested outputs need,\n"
                                 "nothing the cache already holds. Prints a table of the nodes at the end and per-node\n"
                                 "progress while running when stderr is a terminal. Ctrl-C cancels cleanly.\n"
                                 "A failing node cancels only the nodes that need its outputs; independent branches\n"
                                 "still run and are cached, every failure is listed at the end, and a re-run computes\n"
                                 "only what is missing (--fail-fast: stop everything at the first failure).\n\noptions:\n") +
                             kRunOptionsHelp +
                             "\nexit codes: 0 ok, 1 a node failed / cancelled / --verify found a stale node, 2 invalid graph or usage";

}  // namespace
}  // namespace iif::cli

IIF_CLI_COMMAND("run", "run a graph", iif::cli::kRunHelp, iif::cli::run_main);
IIF_CLI_COMMAND("validate", "check graphs without running them",
                "usage: iif validate FILE... [--set-file FILE]... [--set KEY=VALUE]... [--plugin PATH]... [--expand] [--keys]\n\n"
                "Parses and validates each graph (or sweep file, with every variant) against the node schemas and prints every error with its\n"
                "JSON path. Exit codes: 0 all valid, 2 at least one invalid.\n\n"
                "  --expand  print each graph with its includes expanded (JSON), what one would write by hand,\n"
                "            instead of validating it (errors of the includes are still reported)\n"
                "  --keys    after the ok line, one line per node: id, type, cache key (fingerprints read the\n"
                "            scene's files, so --set scene=DIR must name a real scene)",
                iif::cli::validate_main);
