// Helpers the engine tests share: a temporary folder per test, and reading a run's results.
#pragma once
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>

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

}  // namespace iif::testing
