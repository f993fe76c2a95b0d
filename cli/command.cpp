#include "command.h"

#include <cstdio>
#include <exception>

namespace iif::cli {

std::map<std::string, Command>& command_table() {
  static std::map<std::string, Command> table;
  return table;
}

CommandRegistrar::CommandRegistrar(Command c) {
  std::string name = c.name;
  command_table()[name] = std::move(c);
}

int dispatch(const std::string& name, const std::vector<std::string>& args) {
  auto it = command_table().find(name);
  if (it == command_table().end()) {
    std::fprintf(stderr, "iif: unknown command '%s' (see `iif --help`)\n", name.c_str());
    return kExitUsage;
  }
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::printf("%s\n", it->second.help.c_str());
      return kExitOk;
    }
  try {
    return it->second.fn(args);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "iif %s: %s (see `iif %s --help`)\n", name.c_str(), e.what(), name.c_str());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iif %s: error: %s\n", name.c_str(), e.what());
    return kExitFailed;
  }
}

std::optional<std::string> ParsedArgs::value(const std::string& option) const {
  auto it = options.find(option);
  if (it == options.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

std::vector<std::string> ParsedArgs::values(const std::string& option) const {
  auto it = options.find(option);
  return it == options.end() ? std::vector<std::string>{} : it->second;
}

ParsedArgs parse_args(const std::vector<std::string>& args, const std::set<std::string>& flags,
                      const std::set<std::string>& options) {
  ParsedArgs p;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.size() < 2 || a[0] != '-' || a == "-") {
      p.positionals.push_back(a);
      continue;
    }
    if (a == "--") {
      for (++i; i < args.size(); ++i) p.positionals.push_back(args[i]);
      break;
    }
    std::string name = a, value;
    bool inline_value = false;
    if (auto eq = a.find('='); eq != std::string::npos && a.rfind("--", 0) == 0) {
      name = a.substr(0, eq);
      value = a.substr(eq + 1);
      inline_value = true;
    }
    if (flags.count(name)) {
      if (inline_value) throw UsageError(name + " takes no value");
      p.flags.insert(name);
    } else if (options.count(name)) {
      if (!inline_value) {
        if (i + 1 >= args.size()) throw UsageError(name + " needs a value");
        value = args[++i];
      }
      p.options[name].push_back(value);
    } else {
      throw UsageError("unknown option '" + name + "'");
    }
  }
  return p;
}

int parse_int(const std::string& option, const std::string& text) {
  try {
    size_t pos = 0;
    int v = std::stoi(text, &pos);
    if (pos == text.size()) return v;
  } catch (...) {
  }
  throw UsageError(option + ": expected an integer, got '" + text + "'");
}

}  // namespace iif::cli
