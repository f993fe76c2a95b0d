// Cache-entry locks: exclusive creation, heartbeat, stale holders (dead process, lost host),
// the wait's outcomes, and two processes on one cache computing a node once.
#include "iif/cache_lock.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "engine_test_util.h"
#include "iif/cache.h"

namespace iif {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace std::chrono_literals;
using testing::spawn;

std::string host() {
  char name[256] = {};
  ::gethostname(name, sizeof name - 1);
  return name;
}

void set_mtime_ago(const fs::path& file, std::chrono::seconds ago) {
  struct timespec times[2];
  ::clock_gettime(CLOCK_REALTIME, &times[0]);
  times[0].tv_sec -= ago.count();
  times[1] = times[0];
  ASSERT_EQ(::utimensat(AT_FDCWD, file.c_str(), times, 0), 0);
}

// The pid of a process that has exited and been reaped.
pid_t dead_pid() {
  pid_t p = spawn({"/bin/true"});
  int st = 0;
  ::waitpid(p, &st, 0);
  return p;
}

bool wait_for_file(const fs::path& file, std::chrono::seconds limit) {
  auto until = std::chrono::steady_clock::now() + limit;
  while (!fs::exists(file)) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

const Hash128 kKey = Hasher().str("a node").finish();

TEST(CacheLock, ExclusiveAndRemovedWhenDropped) {
  testing::TempDir dir("cache_lock_test");
  DiskStore store(dir.path());
  const fs::path file = store.lock_path(kKey);
  EXPECT_EQ(file, dir.path() / "locks" / (kKey.hex() + ".lock"));
  auto first = CacheLock::try_create(file, 1s);
  ASSERT_TRUE(first);
  std::string error;
  EXPECT_FALSE(CacheLock::try_create(file, 1s, &error));
  EXPECT_EQ(error, "");  // held, not an error
  LockHolder h;
  ASSERT_TRUE(inspect_lock(file, 1min, h));
  EXPECT_EQ(h.host, host());
  EXPECT_EQ(h.pid, ::getpid());
  EXPECT_FALSE(h.stale) << h.why_stale;
  first.reset();
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(inspect_lock(file, 1min, h));
  EXPECT_TRUE(CacheLock::try_create(file, 1s));
}

TEST(CacheLock, DroppingALockThatWasReplacedLeavesTheReplacement) {
  testing::TempDir dir("cache_lock_test");
  const fs::path file = dir.path() / "x.lock";
  auto mine = CacheLock::try_create(file, 1s);
  ASSERT_TRUE(mine);
  fs::remove(file);  // a waiter judged us stale ...
  auto theirs = CacheLock::try_create(file, 1s);  // ... and took its own
  ASSERT_TRUE(theirs);
  mine.reset();
  EXPECT_TRUE(fs::exists(file));
}

TEST(CacheLock, TheHolderKeepsItFresh) {
  testing::TempDir dir("cache_lock_test");
  const fs::path file = dir.path() / "x.lock";
  auto lock = CacheLock::try_create(file, 20ms);
  ASSERT_TRUE(lock);
  set_mtime_ago(file, 1h);
  LockHolder h;
  ASSERT_TRUE(inspect_lock(file, 10min, h));
  EXPECT_GT(h.age_s, 3000);
  std::this_thread::sleep_for(200ms);
  ASSERT_TRUE(inspect_lock(file, 10min, h));
  EXPECT_LT(h.age_s, 5.0);
  EXPECT_FALSE(h.stale);
}

TEST(CacheLock, AHolderOfThisHostThatExitedIsStale) {
  testing::TempDir dir("cache_lock_test");
  const fs::path file = dir.path() / "x.lock";
  std::ofstream(file) << host() << " " << dead_pid() << " 0\n";
  LockHolder h;
  ASSERT_TRUE(inspect_lock(file, 10min, h));  // fresh by mtime, but its process is gone
  EXPECT_TRUE(h.stale);
  EXPECT_NE(h.why_stale.find("has exited"), std::string::npos) << h.why_stale;
}

TEST(CacheLock, ALockUntouchedPastStaleAfterIsStale) {
  testing::TempDir dir("cache_lock_test");
  const fs::path file = dir.path() / "x.lock";
  // Another host: its process cannot be checked from here, only its heartbeat.
  std::ofstream(file) << "some-other-host 4242 0\n";
  LockHolder h;
  ASSERT_TRUE(inspect_lock(file, 10min, h));
  EXPECT_FALSE(h.stale);
  EXPECT_EQ(h.host, "some-other-host");
  EXPECT_EQ(h.pid, 4242);
  set_mtime_ago(file, std::chrono::seconds(11 * 60));
  ASSERT_TRUE(inspect_lock(file, 10min, h));
  EXPECT_TRUE(h.stale);
  EXPECT_NE(h.why_stale.find("not touched for"), std::string::npos) << h.why_stale;
  // An unreadable holder is judged by its heartbeat alone.
  std::ofstream(file) << "garbage";
  ASSERT_TRUE(inspect_lock(file, 10min, h));
  EXPECT_FALSE(h.stale);
}

TEST(CacheClaim, ReadyWhenTheEntryExistsElseTheLock) {
  testing::TempDir dir("cache_lock_test");
  DiskStore store(dir.path());
  CacheClaim c = claim_cache_entry(store, kKey, nullptr);
  ASSERT_TRUE(c.lock);
  EXPECT_FALSE(c.ready);
  EXPECT_EQ(c.note, "");
  EXPECT_TRUE(fs::exists(store.lock_path(kKey)));
  c.lock.reset();
  ASSERT_TRUE(store.write(kKey, "t", 1, {1, 2, 3}));
  c = claim_cache_entry(store, kKey, nullptr);
  EXPECT_TRUE(c.ready);
  EXPECT_FALSE(c.lock);
  EXPECT_FALSE(fs::exists(store.lock_path(kKey)));
}

TEST(CacheClaim, WaitsForTheHolderAndReadsWhatItStored) {
  testing::TempDir dir("cache_lock_test");
  DiskStore store(dir.path());
  auto held = CacheLock::try_create(store.lock_path(kKey), 1s);
  ASSERT_TRUE(held);
  std::thread holder([&] {
    std::this_thread::sleep_for(300ms);
    store.write(kKey, "t", 1, {1, 2, 3});
    held.reset();
  });
  CacheClaim c = claim_cache_entry(store, kKey, nullptr);
  holder.join();
  EXPECT_TRUE(c.ready);
  EXPECT_FALSE(c.lock);
  EXPECT_GE(c.waited_s, 0.25);
  EXPECT_EQ(c.note, "");
}

TEST(CacheClaim, AHolderThatFailsHandsTheLockOn) {
  testing::TempDir dir("cache_lock_test");
  DiskStore store(dir.path());
  auto held = CacheLock::try_create(store.lock_path(kKey), 1s);
  std::thread holder([&] {
    std::this_thread::sleep_for(200ms);
    held.reset();  // gave up without storing anything (the node failed)
  });
  CacheClaim c = claim_cache_entry(store, kKey, nullptr);
  holder.join();
  EXPECT_FALSE(c.ready);
  EXPECT_TRUE(c.lock);
  EXPECT_GE(c.waited_s, 0.15);
}

TEST(CacheClaim, BreaksAStaleLock) {
  testing::TempDir dir("cache_lock_test");
  DiskStore store(dir.path());
  fs::create_directories(store.lock_path(kKey).parent_path());
  std::ofstream(store.lock_path(kKey)) << host() << " " << dead_pid() << " 0\n";
  CacheClaim c = claim_cache_entry(store, kKey, nullptr);
  ASSERT_TRUE(c.lock);
  EXPECT_NE(c.note.find("removed stale lock"), std::string::npos) << c.note;
  EXPECT_NE(c.note.find("has exited"), std::string::npos) << c.note;
  LockHolder h;
  ASSERT_TRUE(inspect_lock(store.lock_path(kKey), 1min, h));
  EXPECT_EQ(h.pid, ::getpid());  // ours now
}

TEST(CacheClaim, GivesUpAfterTheTimeoutOrWhenCancelled) {
  testing::TempDir dir("cache_lock_test");
  DiskStore store(dir.path());
  auto held = CacheLock::try_create(store.lock_path(kKey), 1s);
  CacheLockOptions opt;
  opt.timeout = 300ms;
  CacheClaim c = claim_cache_entry(store, kKey, nullptr, opt);
  EXPECT_FALSE(c.ready);
  EXPECT_FALSE(c.lock);
  EXPECT_GE(c.waited_s, 0.3);
  EXPECT_NE(c.note.find("computing it here as well"), std::string::npos) << c.note;
  EXPECT_NE(c.note.find(std::to_string(::getpid())), std::string::npos) << c.note;  // names the holder

  auto t0 = std::chrono::steady_clock::now();
  c = claim_cache_entry(store, kKey, [&] { return std::chrono::steady_clock::now() - t0 > 200ms; });
  EXPECT_FALSE(c.ready);
  EXPECT_FALSE(c.lock);
  EXPECT_LT(c.waited_s, 5.0);
  EXPECT_EQ(c.note, "");
}

TEST(CacheClaim, NoLockPossibleMeansComputingWithoutOne) {
  testing::TempDir dir("cache_lock_test");
  std::ofstream(dir.path() / "file") << "not a folder";
  DiskStore store(dir.path() / "file");  // <root>/locks cannot be created
  CacheClaim c = claim_cache_entry(store, kKey, nullptr);
  EXPECT_FALSE(c.ready);
  EXPECT_FALSE(c.lock);
  EXPECT_NE(c.note.find("cannot create"), std::string::npos) << c.note;
  EXPECT_NE(c.note.find("computing without a lock"), std::string::npos) << c.note;
}

TEST(CacheLock, GcRemovesOnlyOldLocks) {
  testing::TempDir dir("cache_lock_test");
  DiskStore store(dir.path());
  const Hash128 other = Hasher().str("another node").finish();
  auto live = CacheLock::try_create(store.lock_path(kKey), 1s);
  ASSERT_TRUE(live);
  std::ofstream(store.lock_path(other)) << "gone-host 1 0\n";
  set_mtime_ago(store.lock_path(other), 2h);
  EXPECT_EQ(store.stats().entries, 0u);  // locks are not entries
  auto g = store.gc(1 << 30);
  EXPECT_EQ(g.removed, 1u);
  EXPECT_TRUE(fs::exists(store.lock_path(kKey)));
  EXPECT_FALSE(fs::exists(store.lock_path(other)));
}

// Two processes (engine_test_runner) on one cache. Graph: b (cached) -> c (never cached; creates
// c_ran each time it runs) -> a (slow until the file `go` exists) -> output.
json two_process_graph(const fs::path& dir) {
  json doc = json::parse(R"({"nodes": [
      {"id": "b", "type": "test.const", "params": {"value": 2}},
      {"id": "c", "type": "test.touch", "inputs": {"x": "b.out"}},
      {"id": "a", "type": "test.slow", "inputs": {"x": "c.out"}, "params": {"value": 40, "ms": 60000}}],
    "outputs": {"a": "a.out"}})");
  doc["nodes"][1]["params"]["path"] = (dir / "c_ran").string();
  doc["nodes"][2]["params"]["marker"] = (dir / "a_started").string();
  doc["nodes"][2]["params"]["release"] = (dir / "go").string();
  std::ofstream(dir / "g.json") << doc.dump();
  return doc;
}

json read_json(const fs::path& file) {
  std::ifstream in(file);
  return json::parse(in);
}

std::string node_status(const json& report, const std::string& id) {
  for (const auto& n : report["nodes"])
    if (n["id"] == id) return n["status"];
  return "absent";
}

int exit_code(pid_t p) {
  int st = 0;
  ::waitpid(p, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(CacheLockProcesses, TheSecondWaitsForTheFirstInsteadOfComputing) {
  testing::TempDir dir("cache_lock_test");
  two_process_graph(dir.path());
  const std::string g = (dir.path() / "g.json").string(), cache = (dir.path() / "cache").string();
  pid_t p1 = spawn({IIF_TEST_RUNNER, g, cache, (dir.path() / "r1.json").string()});
  ASSERT_GT(p1, 0);
  ASSERT_TRUE(wait_for_file(dir.path() / "a_started", 60s));  // p1 holds a's lock now
  fs::remove(dir.path() / "c_ran");
  pid_t p2 = spawn({IIF_TEST_RUNNER, g, cache, (dir.path() / "r2.json").string()});
  ASSERT_GT(p2, 0);
  // p2 has planned to compute a (it found no entry) once it ran c, a's producer.
  EXPECT_TRUE(wait_for_file(dir.path() / "c_ran", 60s));
  std::this_thread::sleep_for(200ms);
  std::ofstream(dir.path() / "go") << "go\n";
  EXPECT_EQ(exit_code(p1), 0);
  EXPECT_EQ(exit_code(p2), 0);
  json r1 = read_json(dir.path() / "r1.json"), r2 = read_json(dir.path() / "r2.json");
  EXPECT_EQ(node_status(r1, "a"), "ran");
  EXPECT_EQ(node_status(r2, "a"), "cached") << r2.dump(1);  // without the lock it would have run again
  EXPECT_EQ(node_status(r2, "c"), "ran");
  EXPECT_EQ(r1["outputs"]["a"], 42.0);
  EXPECT_EQ(r2["outputs"]["a"], 42.0);
  EXPECT_EQ(r1["nodes"][2]["key"], r2["nodes"][2]["key"]);
  EXPECT_FALSE(r2.contains("warnings")) << r2.dump(1);
  EXPECT_TRUE(fs::is_empty(fs::path(cache) / "locks"));  // both dropped their locks
}

TEST(CacheLockProcesses, AKilledHolderLosesNothingCachedAndItsLockIsBroken) {
  testing::TempDir dir("cache_lock_test");
  two_process_graph(dir.path());
  const std::string g = (dir.path() / "g.json").string(), cache = (dir.path() / "cache").string();
  pid_t p1 = spawn({IIF_TEST_RUNNER, g, cache, (dir.path() / "r1.json").string()});
  ASSERT_GT(p1, 0);
  ASSERT_TRUE(wait_for_file(dir.path() / "a_started", 60s));
  ::kill(p1, SIGKILL);  // like scancel after its grace period, or a node failure
  EXPECT_EQ(exit_code(p1), -1);
  EXPECT_FALSE(fs::exists(dir.path() / "r1.json"));
  ASSERT_FALSE(fs::is_empty(fs::path(cache) / "locks"));  // its lock is left behind
  std::ofstream(dir.path() / "go") << "go\n";
  pid_t p2 = spawn({IIF_TEST_RUNNER, g, cache, (dir.path() / "r2.json").string()});
  EXPECT_EQ(exit_code(p2), 0);
  json r2 = read_json(dir.path() / "r2.json");
  EXPECT_EQ(node_status(r2, "b"), "cached");  // stored before the kill
  EXPECT_EQ(node_status(r2, "a"), "ran");
  EXPECT_EQ(r2["outputs"]["a"], 42.0);
  ASSERT_TRUE(r2.contains("warnings")) << r2.dump(1);
  EXPECT_NE(r2["warnings"].dump().find("removed stale lock"), std::string::npos) << r2["warnings"].dump();
  EXPECT_TRUE(fs::is_empty(fs::path(cache) / "locks"));
}

}  // namespace
}  // namespace iif
