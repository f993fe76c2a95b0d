// Helpers the engine tests share: a temporary folder per test, reading a run's results, and
// starting a second process (the cache's concurrent-writer tests).
#pragma once
#include <spawn.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "iif/executor.h"
#include "iif/values.h"

namespace iif::testing {

// A fresh folder under the system's temporary directory, removed with the object; `tag` names
// the test file so parallel ctest processes never share one.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path_ = std::filesystem::temp_directory_path() /
            ("iif_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  static inline int counter_ = 0;
};

// The Number output `name` of a run.
inline double number(const RunResult& r, const std::string& name) {
  return std::dynamic_pointer_cast<const Number>(r.outputs.at(name))->value;
}

// A node's status in a run ("ran", "cached", "failed", ...), or "absent".
inline std::string status(const RunResult& r, const std::string& id) {
  const NodeRecord* n = r.find(id);
  return n ? to_string(n->status) : "absent";
}

// Starts args[0] (a path, not searched on PATH) with args as its argv and this environment;
// the child's pid, or -1 when it could not be started.
inline pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

}  // namespace iif::testing
