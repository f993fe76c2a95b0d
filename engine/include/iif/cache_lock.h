// Cross-process locks on disk-cache entries, so that two runs on one cache (two Slurm tasks of a
// sweep, two terminals) that need the same node at the same time compute it once: the first
// takes the node's lock and computes, the second waits for the entry and reads it.
//
// A lock is a small file <cache>/locks/<node key>.lock, created with O_EXCL, holding
// "<host> <pid> <unix time>". Locks live apart from objects/ so that `iif cache stats/gc` and
// readers never mistake one for an entry. The holder refreshes the file's mtime every heartbeat
// while it computes. A lock is stale, and a waiter removes it and takes its own, when its holder
// is a process of this host that no longer exists (a killed task) or its mtime is older than
// stale_after (a lost node: no heartbeat). Locks only save work: entries are written atomically
// whatever happens, so a lock that is lost, wrongly broken or waited on past the timeout costs a
// recomputation, never a corrupt or wrong entry.
#pragma once
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "iif/hash.h"

namespace iif {

class DiskStore;

struct CacheLockOptions {
  // The holder touches its lock this often; a lock untouched for stale_after is abandoned. The
  // gap absorbs a busy file server and modest clock skew between hosts.
  std::chrono::milliseconds heartbeat{std::chrono::seconds(15)};
  std::chrono::milliseconds stale_after{std::chrono::minutes(3)};
  // The longest wait for a live holder; then this process computes the node as well.
  std::chrono::milliseconds timeout{std::chrono::hours(12)};
  std::chrono::milliseconds poll{std::chrono::milliseconds(100)};  // first poll interval (grows to 1 s)
};

// A lock this process holds. Dropping it stops the heartbeat and removes the file, unless the
// file is no longer ours (a waiter judged us stale and replaced it).
class CacheLock {
 public:
  ~CacheLock();
  CacheLock(const CacheLock&) = delete;
  CacheLock& operator=(const CacheLock&) = delete;
  const std::filesystem::path& path() const;

  // Creates `file` exclusively. nullptr when it exists (errno EEXIST) or cannot be created
  // (*error says why: read-only cache, permissions).
  static std::unique_ptr<CacheLock> try_create(const std::filesystem::path& file, std::chrono::milliseconds heartbeat,
                                               std::string* error = nullptr);

 private:
  struct Impl;
  explicit CacheLock(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Who holds a lock file, as far as its text says, and whether it is abandoned.
struct LockHolder {
  std::string host;
  long pid = 0;
  double age_s = 0;  // since the holder last touched it
  bool stale = false;
  std::string why_stale;  // "process 123 on this host has exited" / "not touched for 400 s"
};
// false when the file does not exist (any more).
bool inspect_lock(const std::filesystem::path& file, std::chrono::milliseconds stale_after, LockHolder& out);

struct CacheClaim {
  std::unique_ptr<CacheLock> lock;  // held: compute the node, store it, then drop the lock
  bool ready = false;               // the entry is on disk now (another process stored it): read it
  double waited_s = 0;              // time spent waiting for another holder
  // Set when something is worth a warning: a stale lock broken, a wait timed out, a lock that
  // could not be created (the node is then computed without one).
  std::string note;
};

// Before computing the node `key` of a disk-cached run: returns ready when its entry exists,
// else takes its lock, waiting while another live process holds it (until the entry appears, the
// lock goes away or turns stale, options.timeout passes, or cancelled() says so). Without the
// lock and not ready (timeout, cancelled, no lock possible) the caller computes anyway.
CacheClaim claim_cache_entry(const DiskStore& store, const Hash128& key, const std::function<bool()>& cancelled,
                             const CacheLockOptions& options = {});

}  // namespace iif
