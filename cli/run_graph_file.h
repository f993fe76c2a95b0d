// Running a graph file exactly like `iif run` does, for other subcommands (`iif demo`) to reuse.
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "iif/executor.h"
#include "iif/graph.h"
#include "iif/registry.h"

namespace iif::cli {

struct RunArgs {
  std::filesystem::path graph;
  std::vector<std::filesystem::path> set_files;  // --set-file FILE, applied in order before `sets`
  std::vector<std::string> sets;     // "key=value", as given to --set
  std::vector<std::string> outputs;  // --output NAME; empty = all graph outputs
  std::optional<std::filesystem::path> out;     // --out DIR
  std::optional<std::filesystem::path> cache;   // --cache DIR; default_cache_dir() when unset
  std::optional<std::filesystem::path> report;  // --report FILE
  bool no_cache = false;
  bool verify = false;
  bool quiet = false;  // no table at the end
  bool fail_fast = false;  // --fail-fast: the first failure cancels the whole run
  int threads = 0;
  std::vector<std::filesystem::path> plugins;  // --plugin PATH (IIF_PLUGIN_PATH is added too)
};

// The options `iif run` accepts, for commands that forward them.
extern const char* const kRunOptionsHelp;

// Parses `iif run` arguments (GRAPH and options); throws UsageError.
RunArgs parse_run_args(const std::vector<std::string>& args);

// The overrides of a command line: every --set-file in order (its errors propagate as thrown),
// then every --set (a malformed one throws UsageError "--set: ...").
std::vector<Override> command_line_overrides(const std::vector<std::filesystem::path>& set_files,
                                             const std::vector<std::string>& sets);

// The built-in nodes plus the plugins named by `plugins` and IIF_PLUGIN_PATH. A plugin that
// fails to load is warned about on stderr (once, naming the file and why) and left out; see
// Registry::failed_plugins().
Registry make_registry(const std::vector<std::filesystem::path>& plugins);

// Loads, validates and runs the graph, prints the table and every failure / cancelled node /
// missing output, writes --report and the outputs that were produced to --out. Returns the exit
// code (0 ok, 1 a node failed or the run was cancelled, 2 invalid graph or usage); the run's
// result goes to *result when given (also on exit code 1).
int run_graph_file(const RunArgs& args, RunResult* result = nullptr);

}  // namespace iif::cli
