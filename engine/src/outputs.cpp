// Writing graph outputs to the --out folder: FileSets at their relative paths, small values as
// JSON. Every file goes to a temporary name first and is renamed, so a killed run never leaves
// a half-written output behind.
#include <unistd.h>

#include <fstream>

#include "iif/executor.h"
#include "iif/values.h"

namespace iif {
namespace fs = std::filesystem;

namespace {
void write_file_atomic(const fs::path& path, const void* data, size_t size) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  if (ec) throw std::runtime_error("cannot create folder " + path.parent_path().string() + ": " + ec.message());
  fs::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp);
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
  }
}
}  // namespace

std::vector<fs::path> write_outputs(const RunResult& result, const fs::path& dir) {
  std::vector<fs::path> written;
  for (const auto& [name, value] : result.outputs) {
    if (!value) continue;
    if (auto files = std::dynamic_pointer_cast<const FileSet>(value)) {
      for (const auto& f : files->files) {
        fs::path p = dir / fs::path(f.path);
        write_file_atomic(p, f.bytes.data(), f.bytes.size());
        written.push_back(p);
      }
      continue;
    }
    nlohmann::json j;
    if (auto v = std::dynamic_pointer_cast<const Json>(value)) j = v->value;
    else if (auto num = std::dynamic_pointer_cast<const Number>(value)) j = num->value;
    else if (auto t = std::dynamic_pointer_cast<const Text>(value)) j = t->value;
    else continue;
    std::string text = j.dump(2) + "\n";
    fs::path p = dir / (name + ".json");
    write_file_atomic(p, text.data(), text.size());
    written.push_back(p);
  }
  return written;
}

}  // namespace iif
