// The result cache: an in-process memory table in front of a content-addressed store on disk.
//
// Disk layout: <root>/objects/ab/cdef... (the 32 hex digits of a key, split after two). Each
// entry is one file: a header (magic, format version, type name, type version, payload length,
// checksum) and the serialised payload. Writes go to a temporary file beside the entry and are
// renamed into place, so a reader sees a whole entry or none, whatever runs concurrently or dies.
// Two processes about to compute the same node coordinate through a lock file (cache_lock.h), so
// that the second waits for the first's entry instead of computing it again.
// A corrupt, truncated or stale entry reads as a miss with a warning, never as a value.
//
// What is stored per node run: one value entry per output port (key = value_key(node key, port))
// and one small meta entry (key = node key) with the output ports, the published metrics, the
// skip reason and the compute time, so that a cached node still contributes to the run report.
#pragma once
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "iif/hash.h"
#include "iif/node.h"
#include "iif/registry.h"
#include "iif/value.h"

namespace iif {

// $XDG_CACHE_HOME/iif, else ~/.cache/iif, else ./.iif-cache.
std::filesystem::path default_cache_dir();
// "2G", "500M", "64k", "1234" (bytes; binary multiples). Throws std::invalid_argument.
uint64_t parse_size(std::string_view text);
std::string format_size(uint64_t bytes);

Hash128 value_key(const Hash128& node_key, std::string_view port);

struct NodeMeta {
  std::vector<std::pair<std::string, std::string>> outputs;  // port -> value type name
  std::map<std::string, double> metrics;                     // short names, as the node published them
  bool skipped = false;
  std::string skip_reason;
  double seconds = 0;  // compute time of the run that produced the entry
  nlohmann::json to_json() const;
  static NodeMeta from_json(const nlohmann::json& j);  // throws on a malformed document
};

class DiskStore {
 public:
  explicit DiskStore(std::filesystem::path root);
  const std::filesystem::path& root() const { return root_; }
  std::filesystem::path entry_path(const Hash128& key) const;
  // <root>/locks/<key>.lock: held while a process computes the node `key` (cache_lock.h).
  std::filesystem::path lock_path(const Hash128& key) const;

  // Atomic write (temporary file + rename). Returns false and sets *warning on an I/O error.
  bool write(const Hash128& key, std::string_view type_name, uint32_t type_version,
             const std::vector<unsigned char>& payload, std::string* warning = nullptr);

  enum class ReadStatus { Missing, Ok, Corrupt };
  struct Entry {
    std::string type_name;
    uint32_t type_version = 0;
    std::vector<unsigned char> payload;
  };
  // Corrupt: *why says what is wrong (bad magic, truncated, checksum mismatch, ...).
  ReadStatus read(const Hash128& key, Entry& out, std::string* why = nullptr) const;
  bool exists(const Hash128& key) const;
  void touch(const Hash128& key) const;  // marks an entry recently used (gc is LRU by mtime)
  bool remove(const Hash128& key) const;

  struct Stats {
    size_t entries = 0;
    uint64_t bytes = 0;
    size_t temp_files = 0;  // left by killed writers; gc removes old ones
    uint64_t temp_bytes = 0;
    std::filesystem::file_time_type oldest{}, newest{};
  };
  Stats stats() const;
  struct GcResult {
    size_t removed = 0, kept = 0;
    uint64_t freed_bytes = 0, kept_bytes = 0;
  };
  // Removes least recently used entries until the store holds at most max_bytes, and temporary
  // files and locks older than an hour (a live lock is touched every few seconds).
  GcResult gc(uint64_t max_bytes) const;

  // Test hook: called while an entry's temporary file is half written (simulates a killed writer).
  static std::function<void()>& mid_write_hook();

 private:
  std::filesystem::path root_;
};

class Cache {
 public:
  // Memory only when disk_dir is empty.
  explicit Cache(std::optional<std::filesystem::path> disk_dir = std::nullopt);
  DiskStore* disk() { return disk_ ? &*disk_ : nullptr; }

  // Memory first, then disk (when allow_disk). nullopt on a miss; warnings go to *warning.
  std::optional<NodeMeta> find_meta(const Hash128& node_key, bool allow_disk, std::string* warning = nullptr);
  // nullptr on a miss or an unreadable entry (with *warning saying why).
  ValuePtr load_value(const Hash128& node_key, const std::string& port, const Registry& registry, bool allow_disk,
                      std::string* warning = nullptr);
  // Stores a node's outputs and meta according to its policy (None: nothing; Memory: this
  // process; Disk: both). Disk errors become warnings: a run never fails because of its cache.
  void store(const Hash128& node_key, const NodeMeta& meta, const std::map<std::string, ValuePtr>& outputs,
             CachePolicy policy, const Registry& registry, std::vector<std::string>* warnings = nullptr);

  void clear_memory();
  size_t memory_values() const;

 private:
  std::optional<DiskStore> disk_;
  mutable std::mutex mutex_;
  std::unordered_map<Hash128, ValuePtr> values_;
  std::unordered_map<Hash128, NodeMeta> metas_;
};

}  // namespace iif
