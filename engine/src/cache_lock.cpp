// Cross-process cache-entry locks (see cache_lock.h for the protocol and why it is safe).
#include "iif/cache_lock.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <ctime>
#include <fstream>
#include <mutex>
#include <thread>

#include "iif/cache.h"

namespace iif {
namespace fs = std::filesystem;

namespace {
std::string this_host() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "?";
  return name;
}
std::string fmt_s(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f s", s);
  return buf;
}
}  // namespace

struct CacheLock::Impl {
  fs::path path;
  int fd = -1;
  std::mutex m;
  std::condition_variable cv;
  bool stop = false;
  std::thread heartbeat;
};

CacheLock::CacheLock(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

const fs::path& CacheLock::path() const { return impl_->path; }

std::unique_ptr<CacheLock> CacheLock::try_create(const fs::path& file, std::chrono::milliseconds heartbeat,
                                                 std::string* error) {
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (errno != EEXIST && error) *error = "cannot create " + file.string() + ": " + std::strerror(errno);
    return nullptr;
  }
  const std::string text = this_host() + " " + std::to_string(::getpid()) + " " + std::to_string(std::time(nullptr)) + "\n";
  // A short write leaves a lock whose holder is unknown: it is still judged by its heartbeat.
  [[maybe_unused]] ssize_t w = ::write(fd, text.data(), text.size());
  auto impl = std::make_unique<Impl>();
  impl->path = file;
  impl->fd = fd;
  Impl* p = impl.get();
  impl->heartbeat = std::thread([p, heartbeat] {
    std::unique_lock lock(p->m);
    while (!p->cv.wait_for(lock, heartbeat, [p] { return p->stop; })) ::futimens(p->fd, nullptr);
  });
  return std::unique_ptr<CacheLock>(new CacheLock(std::move(impl)));
}

CacheLock::~CacheLock() {
  {
    std::lock_guard lock(impl_->m);
    impl_->stop = true;
  }
  impl_->cv.notify_all();
  impl_->heartbeat.join();
  // Remove the file only while it is still the one we created: a waiter that judged us stale
  // may have replaced it with its own.
  struct stat mine {}, now {};
  if (::fstat(impl_->fd, &mine) == 0 && ::stat(impl_->path.c_str(), &now) == 0 && mine.st_ino == now.st_ino &&
      mine.st_dev == now.st_dev)
    ::unlink(impl_->path.c_str());
  ::close(impl_->fd);
}

bool inspect_lock(const fs::path& file, std::chrono::milliseconds stale_after, LockHolder& out) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return false;
  out = LockHolder{};
  struct timespec now {};
  ::clock_gettime(CLOCK_REALTIME, &now);
  out.age_s = std::max(0.0, static_cast<double>(now.tv_sec - st.st_mtim.tv_sec) +
                                1e-9 * static_cast<double>(now.tv_nsec - st.st_mtim.tv_nsec));
  std::ifstream in(file);
  in >> out.host >> out.pid;
  if (!in) out.pid = 0;
  if (out.pid > 0 && out.host == this_host() && ::kill(static_cast<pid_t>(out.pid), 0) != 0 && errno == ESRCH) {
    out.stale = true;
    out.why_stale = "process " + std::to_string(out.pid) + " on this host has exited";
  } else if (out.age_s * 1000.0 > static_cast<double>(stale_after.count())) {
    out.stale = true;
    out.why_stale = "not touched for " + fmt_s(out.age_s) + " (holder " + (out.host.empty() ? "unknown" : out.host) +
                    " " + std::to_string(out.pid) + " lost?)";
  }
  return true;
}

CacheClaim claim_cache_entry(const DiskStore& store, const Hash128& key, const std::function<bool()>& cancelled,
                             const CacheLockOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const fs::path file = store.lock_path(key);
  CacheClaim claim;
  auto waited = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  auto poll = std::max(options.poll, std::chrono::milliseconds(1));
  for (;;) {
    if (store.exists(key)) {
      claim.ready = true;
      break;
    }
    std::string error;
    if (auto lock = CacheLock::try_create(file, options.heartbeat, &error)) {
      // The holder before us may have stored the entry between our check and our create.
      if (store.exists(key))
        claim.ready = true;
      else
        claim.lock = std::move(lock);
      break;
    }
    if (!error.empty()) {
      claim.note = error + "; computing without a lock";
      break;
    }
    LockHolder holder;
    if (!inspect_lock(file, options.stale_after, holder)) continue;  // released meanwhile
    if (holder.stale) {
      // Two waiters may both judge it stale and one may then remove the other's fresh lock: at
      // worst the node is computed twice.
      std::error_code ec;
      if (!fs::remove(file, ec) && ec) {
        claim.note = "cannot remove stale lock " + file.string() + ": " + ec.message() + "; computing without a lock";
        break;
      }
      claim.note = "removed stale lock " + file.string() + ": " + holder.why_stale;
      continue;
    }
    if (cancelled && cancelled()) break;
    if (waited() * 1000.0 > static_cast<double>(options.timeout.count())) {
      claim.note = "waited " + fmt_s(waited()) + " for " + holder.host + " " + std::to_string(holder.pid) +
                   ", which is computing this node (" + file.string() + "); computing it here as well";
      break;
    }
    std::this_thread::sleep_for(poll);
    poll = std::min(poll * 2, std::chrono::milliseconds(1000));
  }
  claim.waited_s = waited();
  return claim;
}

}  // namespace iif
