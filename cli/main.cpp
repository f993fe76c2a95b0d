// The `iif` program: dispatches to the self-registered subcommands (cli/cmd_*.cpp).
#include <cstdio>
#include <string>
#include <vector>

#include "command.h"

namespace {
void print_usage() {
  std::printf("iif: Intrinsic Image Fusion, as a dataflow graph engine\n\nusage: iif <command> [options]\n\ncommands:\n");
  for (const auto& [name, c] : iif::cli::command_table()) std::printf("  %-10s %s\n", name.c_str(), c.summary.c_str());
  std::printf(
      "\n`iif <command> --help` describes a command. Exit codes: 0 ok, 1 run failed, 2 invalid input or usage.\n");
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_usage();
    return iif::cli::kExitUsage;
  }
  std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    if (cmd == "help" && argc > 2) return iif::cli::dispatch(argv[2], {"--help"});
    print_usage();
    return iif::cli::kExitOk;
  }
  std::vector<std::string> args(argv + 2, argv + argc);
  return iif::cli::dispatch(cmd, args);
}
