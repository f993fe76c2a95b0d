// `iif cache stats` and `iif cache gc --max-size SIZE`.
#include <chrono>
#include <cstdio>
#include <ctime>

#include "command.h"
#include "iif/cache.h"

namespace iif::cli {
namespace {

std::string when(std::filesystem::file_time_type t) {
  auto sys = std::chrono::time_point_cast<std::chrono::system_clock::duration>(
      t - std::filesystem::file_time_type::clock::now() + std::chrono::system_clock::now());
  std::time_t tt = std::chrono::system_clock::to_time_t(sys);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", std::localtime(&tt));
  return buf;
}

int cache_main(const std::vector<std::string>& argv) {
  auto p = parse_args(argv, {}, {"--cache", "--max-size"});
  if (p.positionals.size() != 1 || (p.positionals[0] != "stats" && p.positionals[0] != "gc"))
    throw UsageError("expected `stats` or `gc`");
  DiskStore store(p.value("--cache") ? std::filesystem::path(*p.value("--cache")) : default_cache_dir());
  if (p.positionals[0] == "stats") {
    auto s = store.stats();
    std::printf("cache:     %s\nentries:   %zu\nsize:      %s (%llu bytes)\n", store.root().c_str(), s.entries,
                format_size(s.bytes).c_str(), static_cast<unsigned long long>(s.bytes));
    if (s.entries) std::printf("oldest:    %s\nnewest:    %s\n", when(s.oldest).c_str(), when(s.newest).c_str());
    if (s.temp_files)
      std::printf("temporary: %zu file(s), %s (left by interrupted writers; gc removes those older than 1 h)\n",
                  s.temp_files, format_size(s.temp_bytes).c_str());
    return kExitOk;
  }
  auto max = p.value("--max-size");
  if (!max) throw UsageError("gc needs --max-size SIZE (e.g. 2G)");
  uint64_t bytes = 0;
  try {
    bytes = parse_size(*max);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--max-size: ") + e.what());
  }
  auto g = store.gc(bytes);
  std::printf("removed %zu file(s), %s; kept %zu, %s\n", g.removed, format_size(g.freed_bytes).c_str(), g.kept,
              format_size(g.kept_bytes).c_str());
  return kExitOk;
}

}  // namespace
}  // namespace iif::cli

IIF_CLI_COMMAND("cache", "inspect or shrink the result cache",
                "usage: iif cache stats [--cache DIR]\n"
                "       iif cache gc --max-size SIZE [--cache DIR]\n\n"
                "stats: entries, total size, oldest and newest use.\n"
                "gc: removes least recently used entries until the cache holds at most SIZE (2G, 500M, 1234),\n"
                "and temporary files older than an hour. The default folder is $XDG_CACHE_HOME/iif or\n"
                "~/.cache/iif.",
                iif::cli::cache_main);
