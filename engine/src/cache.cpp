// Memory + disk result cache (see cache.h for the layout and the guarantees).
#include "iif/cache.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <random>

namespace iif {
namespace fs = std::filesystem;

namespace {
constexpr char kMagic[8] = {'I', 'I', 'F', 'C', 'A', 'C', 'H', 'E'};
constexpr uint32_t kFormatVersion = 1;
constexpr const char* kMetaType = "iif.node_meta";
// magic, format version, type version, payload length, checksum (hi, lo), type-name length
constexpr size_t kHeaderFixed = 8 + 4 + 4 + 8 + 16 + 4;

Hash128 entry_checksum(std::string_view type_name, uint32_t type_version, const unsigned char* payload, size_t n) {
  return Hasher().str(type_name).pod(type_version).bytes(payload, n).finish();
}

bool write_all(int fd, const unsigned char* p, size_t n) {
  while (n > 0) {
    ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

bool is_temp_name(const std::string& name) { return name.find(".tmp.") != std::string::npos; }

std::string temp_suffix() {
  static std::atomic<uint64_t> counter{0};
  thread_local std::mt19937_64 rng{std::random_device{}()};
  return ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++) + "." + std::to_string(rng() % 1000000);
}
}  // namespace

fs::path default_cache_dir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return fs::path(x) / "iif";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".cache" / "iif";
  return fs::path(".iif-cache");
}

uint64_t parse_size(std::string_view text) {
  std::string s(text);
  if (s.empty()) throw std::invalid_argument("empty size");
  size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(s, &pos);
  } catch (...) {
    throw std::invalid_argument("expected a size like 2G, 500M or 1234, got '" + s + "'");
  }
  std::string unit = s.substr(pos);
  if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();
  if (unit.size() == 2 && unit[1] == 'i') unit.pop_back();
  double mult = 1;
  if (unit.empty()) mult = 1;
  else if (unit == "k" || unit == "K") mult = 1024.0;
  else if (unit == "m" || unit == "M") mult = 1024.0 * 1024;
  else if (unit == "g" || unit == "G") mult = 1024.0 * 1024 * 1024;
  else if (unit == "t" || unit == "T") mult = 1024.0 * 1024 * 1024 * 1024;
  else throw std::invalid_argument("expected a size like 2G, 500M or 1234, got '" + s + "'");
  if (v < 0) throw std::invalid_argument("size must not be negative: '" + s + "'");
  return static_cast<uint64_t>(v * mult);
}

std::string format_size(uint64_t b) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  double v = static_cast<double>(b);
  int u = 0;
  while (v >= 1024 && u < 4) {
    v /= 1024;
    ++u;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.1f %s", v, units[u]);
  return buf;
}

Hash128 value_key(const Hash128& node_key, std::string_view port) {
  return Hasher().str("iif.value").hash(node_key).str(port).finish();
}

// ---------------------------------------------------------------------------------------------
// NodeMeta

nlohmann::json NodeMeta::to_json() const {
  nlohmann::json outs = nlohmann::json::array();
  for (const auto& [port, type] : outputs) outs.push_back({port, type});
  nlohmann::json j{{"outputs", outs}, {"metrics", metrics}, {"skipped", skipped}, {"seconds", seconds}};
  if (skipped) j["reason"] = skip_reason;
  return j;
}

NodeMeta NodeMeta::from_json(const nlohmann::json& j) {
  NodeMeta m;
  for (const auto& o : j.at("outputs")) m.outputs.emplace_back(o.at(0).get<std::string>(), o.at(1).get<std::string>());
  m.metrics = j.at("metrics").get<std::map<std::string, double>>();
  m.skipped = j.at("skipped").get<bool>();
  if (m.skipped) m.skip_reason = j.at("reason").get<std::string>();
  m.seconds = j.at("seconds").get<double>();
  return m;
}

// ---------------------------------------------------------------------------------------------
// DiskStore

DiskStore::DiskStore(fs::path root) : root_(std::move(root)) {}

fs::path DiskStore::entry_path(const Hash128& key) const {
  std::string h = key.hex();
  return root_ / "objects" / h.substr(0, 2) / h.substr(2);
}

fs::path DiskStore::lock_path(const Hash128& key) const { return root_ / "locks" / (key.hex() + ".lock"); }

std::function<void()>& DiskStore::mid_write_hook() {
  static std::function<void()> hook;
  return hook;
}

bool DiskStore::write(const Hash128& key, std::string_view type_name, uint32_t type_version,
                      const std::vector<unsigned char>& payload, std::string* warning) {
  const fs::path final_path = entry_path(key);
  std::error_code ec;
  fs::create_directories(final_path.parent_path(), ec);
  if (ec) {
    if (warning) *warning = "cache: cannot create " + final_path.parent_path().string() + ": " + ec.message();
    return false;
  }
  Writer header;
  header.bytes(kMagic, sizeof kMagic);
  header.pod(kFormatVersion);
  header.pod(type_version);
  header.pod<uint64_t>(payload.size());
  Hash128 sum = entry_checksum(type_name, type_version, payload.data(), payload.size());
  header.pod(sum.hi);
  header.pod(sum.lo);
  header.pod<uint32_t>(static_cast<uint32_t>(type_name.size()));
  header.bytes(type_name.data(), type_name.size());

  const fs::path tmp = final_path.string() + temp_suffix();
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (warning) *warning = "cache: cannot write " + tmp.string() + ": " + std::strerror(errno);
    return false;
  }
  bool ok = write_all(fd, header.buffer().data(), header.buffer().size());
  size_t half = payload.size() / 2;
  ok = ok && write_all(fd, payload.data(), half);
  if (ok && mid_write_hook()) mid_write_hook()();
  ok = ok && write_all(fd, payload.data() + half, payload.size() - half);
  ok = (::close(fd) == 0) && ok;
  if (ok && std::rename(tmp.c_str(), final_path.c_str()) == 0) return true;
  if (warning) *warning = "cache: cannot write " + final_path.string() + ": " + std::strerror(errno);
  ::unlink(tmp.c_str());
  return false;
}

DiskStore::ReadStatus DiskStore::read(const Hash128& key, Entry& out, std::string* why) const {
  const fs::path path = entry_path(key);
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return ReadStatus::Missing;
  struct stat st {};
  std::vector<unsigned char> buf;
  if (::fstat(fd, &st) == 0 && st.st_size > 0) {
    buf.resize(static_cast<size_t>(st.st_size));
    size_t got = 0;
    while (got < buf.size()) {
      ssize_t r = ::read(fd, buf.data() + got, buf.size() - got);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) break;
      got += static_cast<size_t>(r);
    }
    buf.resize(got);
  }
  ::close(fd);
  auto corrupt = [&](const std::string& what) {
    if (why) *why = path.string() + ": " + what;
    return ReadStatus::Corrupt;
  };
  if (buf.size() < kHeaderFixed) return corrupt("truncated header (" + std::to_string(buf.size()) + " bytes)");
  if (std::memcmp(buf.data(), kMagic, sizeof kMagic) != 0) return corrupt("not an iif cache entry (bad magic)");
  Reader r(buf.data() + sizeof kMagic, buf.size() - sizeof kMagic);
  try {
    auto format = r.pod<uint32_t>();
    if (format != kFormatVersion) return corrupt("cache format " + std::to_string(format) + ", expected " +
                                                 std::to_string(kFormatVersion));
    out.type_version = r.pod<uint32_t>();
    auto length = r.pod<uint64_t>();
    Hash128 sum;
    sum.hi = r.pod<uint64_t>();
    sum.lo = r.pod<uint64_t>();
    auto name_len = r.pod<uint32_t>();
    if (name_len > r.remaining()) return corrupt("truncated header");
    out.type_name.resize(name_len);
    r.bytes(out.type_name.data(), name_len);
    if (r.remaining() != length)
      return corrupt("payload is " + std::to_string(r.remaining()) + " bytes, header says " + std::to_string(length) +
                     " (truncated?)");
    const unsigned char* payload = buf.data() + (buf.size() - length);
    if (entry_checksum(out.type_name, out.type_version, payload, length) != sum) return corrupt("checksum mismatch");
    out.payload.assign(payload, payload + length);
  } catch (const FormatError& e) {
    return corrupt(e.what());
  }
  return ReadStatus::Ok;
}

bool DiskStore::exists(const Hash128& key) const {
  std::error_code ec;
  return fs::is_regular_file(entry_path(key), ec);
}

void DiskStore::touch(const Hash128& key) const { ::utimensat(AT_FDCWD, entry_path(key).c_str(), nullptr, 0); }

bool DiskStore::remove(const Hash128& key) const {
  std::error_code ec;
  return fs::remove(entry_path(key), ec);
}

namespace {
struct FileInfo {
  fs::path path;
  uint64_t size;
  fs::file_time_type mtime;
  bool temp;
};
std::vector<FileInfo> list_objects(const fs::path& root) {
  std::vector<FileInfo> files;
  std::error_code ec;
  fs::path objects = root / "objects";
  if (!fs::is_directory(objects, ec)) return files;
  for (fs::recursive_directory_iterator it(objects, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    std::error_code e2;
    FileInfo f{it->path(), it->file_size(e2), it->last_write_time(e2), is_temp_name(it->path().filename().string())};
    if (!e2) files.push_back(std::move(f));
  }
  return files;
}
}  // namespace

DiskStore::Stats DiskStore::stats() const {
  Stats s;
  bool first = true;
  for (const auto& f : list_objects(root_)) {
    if (f.temp) {
      ++s.temp_files;
      s.temp_bytes += f.size;
      continue;
    }
    ++s.entries;
    s.bytes += f.size;
    if (first || f.mtime < s.oldest) s.oldest = f.mtime;
    if (first || f.mtime > s.newest) s.newest = f.mtime;
    first = false;
  }
  return s;
}

DiskStore::GcResult DiskStore::gc(uint64_t max_bytes) const {
  GcResult g;
  auto files = list_objects(root_);
  const auto stale_temp = fs::file_time_type::clock::now() - std::chrono::hours(1);
  std::vector<FileInfo> entries;
  uint64_t total = 0;
  for (auto& f : files) {
    if (f.temp) {
      std::error_code ec;
      if (f.mtime < stale_temp && fs::remove(f.path, ec)) {
        ++g.removed;
        g.freed_bytes += f.size;
      }
      continue;
    }
    total += f.size;
    entries.push_back(std::move(f));
  }
  // Locks left by killed processes (a live holder touches its lock every few seconds).
  std::error_code ec;
  for (fs::directory_iterator it(root_ / "locks", ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code e2;
    if (it->path().extension() == ".lock" && it->last_write_time(e2) < stale_temp && !e2 && fs::remove(it->path(), e2))
      ++g.removed;
  }
  std::sort(entries.begin(), entries.end(), [](const FileInfo& a, const FileInfo& b) { return a.mtime < b.mtime; });
  for (const auto& f : entries) {
    std::error_code ec;
    if (total > max_bytes && fs::remove(f.path, ec)) {
      total -= f.size;
      ++g.removed;
      g.freed_bytes += f.size;
    } else {
      ++g.kept;
      g.kept_bytes += f.size;
    }
  }
  return g;
}

// ---------------------------------------------------------------------------------------------
// Cache

Cache::Cache(std::optional<fs::path> disk_dir) {
  if (disk_dir && !disk_dir->empty()) disk_.emplace(*disk_dir);
}

std::optional<NodeMeta> Cache::find_meta(const Hash128& node_key, bool allow_disk, std::string* warning) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = metas_.find(node_key); it != metas_.end()) return it->second;
  }
  if (!allow_disk || !disk_) return std::nullopt;
  DiskStore::Entry e;
  std::string why;
  auto status = disk_->read(node_key, e, &why);
  if (status == DiskStore::ReadStatus::Missing) return std::nullopt;
  if (status == DiskStore::ReadStatus::Ok && e.type_name != kMetaType) {
    status = DiskStore::ReadStatus::Corrupt;
    why = disk_->entry_path(node_key).string() + ": holds a " + e.type_name + ", expected node meta";
  }
  if (status == DiskStore::ReadStatus::Ok) {
    try {
      auto j = nlohmann::json::parse(e.payload.begin(), e.payload.end());
      NodeMeta m = NodeMeta::from_json(j);
      disk_->touch(node_key);
      return m;
    } catch (const std::exception& ex) {
      why = disk_->entry_path(node_key).string() + ": malformed node meta: " + ex.what();
    }
  }
  if (warning) *warning = "cache: ignoring corrupt entry " + why + "; recomputing";
  return std::nullopt;
}

ValuePtr Cache::load_value(const Hash128& node_key, const std::string& port, const Registry& registry,
                           bool allow_disk, std::string* warning) {
  const Hash128 key = value_key(node_key, port);
  {
    std::lock_guard lock(mutex_);
    if (auto it = values_.find(key); it != values_.end()) return it->second;
  }
  if (!allow_disk || !disk_) return nullptr;
  DiskStore::Entry e;
  std::string why;
  auto status = disk_->read(key, e, &why);
  if (status == DiskStore::ReadStatus::Missing) {
    if (warning) *warning = "cache: entry " + disk_->entry_path(key).string() + " is missing; recomputing";
    return nullptr;
  }
  ValuePtr v;
  if (status == DiskStore::ReadStatus::Ok) {
    const TypeInfo* type = registry.find_type(e.type_name);
    if (!type) {
      why = disk_->entry_path(key).string() + ": value type '" + e.type_name + "' is not registered";
    } else if (type->version != e.type_version) {
      why = disk_->entry_path(key).string() + ": " + e.type_name + " version " + std::to_string(e.type_version) +
            ", this program writes version " + std::to_string(type->version);
    } else {
      try {
        Reader r(e.payload);
        v = type->deserialize(r);
        if (!r.at_end()) {
          v = nullptr;
          why = disk_->entry_path(key).string() + ": " + std::to_string(r.remaining()) + " bytes left after the " +
                e.type_name + " payload";
        }
      } catch (const std::exception& ex) {
        v = nullptr;
        why = disk_->entry_path(key).string() + ": cannot decode " + e.type_name + ": " + ex.what();
      }
    }
  }
  if (!v) {
    if (warning) *warning = "cache: ignoring unusable entry " + why + "; recomputing";
    return nullptr;
  }
  disk_->touch(key);
  std::lock_guard lock(mutex_);
  values_.emplace(key, v);
  return v;
}

void Cache::store(const Hash128& node_key, const NodeMeta& meta, const std::map<std::string, ValuePtr>& outputs,
                  CachePolicy policy, const Registry& registry, std::vector<std::string>* warnings) {
  if (policy == CachePolicy::None) return;
  if (policy == CachePolicy::Disk && disk_) {
    bool ok = true;
    for (const auto& [port, value] : outputs) {
      Writer w;
      value->serialize(w);
      const TypeInfo* type = registry.find_type(value->type_name());
      uint32_t version = type ? type->version : 0;
      std::string warning;
      if (!type) {
        ok = false;
        if (warnings) warnings->push_back("cache: value type '" + value->type_name() + "' is not registered; not stored on disk");
        break;
      }
      if (!disk_->write(value_key(node_key, port), value->type_name(), version, w.buffer(), &warning)) {
        ok = false;
        if (warnings) warnings->push_back(warning);
        break;
      }
    }
    // The meta entry goes last: it is what makes the node a hit, so it must not precede its values.
    if (ok) {
      std::string text = meta.to_json().dump();
      std::vector<unsigned char> payload(text.begin(), text.end());
      std::string warning;
      if (!disk_->write(node_key, kMetaType, 1, payload, &warning) && warnings) warnings->push_back(warning);
    }
  }
  std::lock_guard lock(mutex_);
  for (const auto& [port, value] : outputs) values_[value_key(node_key, port)] = value;
  metas_[node_key] = meta;
}

void Cache::clear_memory() {
  std::lock_guard lock(mutex_);
  values_.clear();
  metas_.clear();
}

size_t Cache::memory_values() const {
  std::lock_guard lock(mutex_);
  return values_.size();
}

}  // namespace iif
