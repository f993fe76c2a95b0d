// The `iif` command table. A subcommand lives in its own file (cli/cmd_<name>.cpp) and registers
// itself with one line at the bottom, so adding one never touches main.cpp:
//
//   static int scene_main(const std::vector<std::string>& args) { ... return iif::cli::kExitOk; }
//   IIF_CLI_COMMAND("scene", "make synthetic scenes", "usage: iif scene make --preset NAME --out DIR\n...",
//                   scene_main);
//
// `args` excludes the program and command names. `iif <name> --help` prints `help` without
// calling the function. Exit codes: 0 ok, 1 run failed, 2 invalid input or usage.
#pragma once
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace iif::cli {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

using CommandFn = int (*)(const std::vector<std::string>& args);
struct Command {
  std::string name, summary, help;
  CommandFn fn;
};

std::map<std::string, Command>& command_table();
struct CommandRegistrar {
  explicit CommandRegistrar(Command c);
};
// Runs a registered command as if typed on the command line (`iif demo` calls "run" this way).
int dispatch(const std::string& name, const std::vector<std::string>& args);

// Thrown for bad command lines; dispatch() prints it with a pointer to --help and returns 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A small option parser: `flags` take no value, `options` take one (`--x V` or `--x=V`),
// repeatable options collect every value; everything else is positional.
struct ParsedArgs {
  std::set<std::string> flags;
  std::map<std::string, std::vector<std::string>> options;
  std::vector<std::string> positionals;
  bool has(const std::string& flag) const { return flags.count(flag) > 0; }
  std::optional<std::string> value(const std::string& option) const;  // the last one given
  std::vector<std::string> values(const std::string& option) const;
};
ParsedArgs parse_args(const std::vector<std::string>& args, const std::set<std::string>& flags,
                      const std::set<std::string>& options);
int parse_int(const std::string& option, const std::string& text);  // throws UsageError

}  // namespace iif::cli

#define IIF_CLI_CONCAT_INNER(a, b) a##b
#define IIF_CLI_CONCAT(a, b) IIF_CLI_CONCAT_INNER(a, b)
#define IIF_CLI_COMMAND(name, summary, help, fn) \
  static ::iif::cli::CommandRegistrar IIF_CLI_CONCAT(iif_cli_command_, __LINE__)({name, summary, help, fn})
