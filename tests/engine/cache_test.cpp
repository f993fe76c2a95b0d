// The disk cache: round trips, corrupt / truncated / stale entries, interrupted writes, LRU gc,
// and two processes sharing one cache.
#include "iif/cache.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "iif/executor.h"
#include "iif/values.h"
#include "engine_test_util.h"
#include "test_nodes.h"

namespace iif {
namespace {

using testing::number;
using testing::status;
using testing::spawn;

using nlohmann::json;
namespace fs = std::filesystem;

const Registry& reg() {
  static Registry r = testing::test_registry();
  return r;
}

json chain() {
  return json::parse(R"({"nodes": [
      {"id": "a", "type": "test.const", "params": {"value": 3}},
      {"id": "x", "type": "test.scale", "inputs": {"x": "a.out"}, "params": {"factor": 5}}],
    "outputs": {"x": "x.out"}})");
}

struct Outcome {
  RunResult result;
  std::vector<std::string> warnings;
};

Outcome run(const fs::path& dir, const json& doc = chain()) {
  Graph g = build_graph(doc, reg());
  Cache cache(dir);
  RunOptions opt;
  opt.cache = &cache;
  Outcome r;
  opt.log = [&](const LogEvent& e) {
    if (e.level >= LogLevel::Warning) r.warnings.push_back(e.message);
  };
  r.result = run_graph(g, reg(), opt);
  return r;
}

double x_of(const RunResult& r) { return std::dynamic_pointer_cast<const Number>(r.outputs.at("x"))->value; }

fs::path x_value_file(const fs::path& dir) {
  auto keys = compute_keys(build_graph(chain(), reg()));
  return DiskStore(dir).entry_path(value_key(keys["x"], "out"));
}

bool any_contains(const std::vector<std::string>& v, const std::string& s) {
  for (const auto& w : v)
    if (w.find(s) != std::string::npos) return true;
  return false;
}

TEST(DiskStore, RoundTripAndLayout) {
  testing::TempDir dir("cache_test");
  DiskStore store(dir.path());
  Hash128 key = hash_string("k");
  std::vector<unsigned char> payload = {1, 2, 3, 4, 5};
  ASSERT_TRUE(store.write(key, "Thing", 3, payload));
  std::string hex = key.hex();
  EXPECT_TRUE(fs::exists(dir.path() / "objects" / hex.substr(0, 2) / hex.substr(2)));
  DiskStore::Entry e;
  ASSERT_EQ(store.read(key, e), DiskStore::ReadStatus::Ok);
  EXPECT_EQ(e.type_name, "Thing");
  EXPECT_EQ(e.type_version, 3u);
  EXPECT_EQ(e.payload, payload);
  EXPECT_EQ(store.read(hash_string("other"), e), DiskStore::ReadStatus::Missing);
  auto s = store.stats();
  EXPECT_EQ(s.entries, 1u);
  EXPECT_EQ(s.temp_files, 0u);
}

TEST(DiskStore, DetectsCorruptionOfEveryKind) {
  testing::TempDir dir("cache_test");
  DiskStore store(dir.path());
  Hash128 key = hash_string("k");
  std::vector<unsigned char> payload(1000, 7);
  ASSERT_TRUE(store.write(key, "Thing", 1, payload));
  const fs::path p = store.entry_path(key);
  const auto size = fs::file_size(p);
  DiskStore::Entry e;
  std::string why;
  {  // a flipped payload byte
    std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size - 10));
    f.put(8);
  }
  EXPECT_EQ(store.read(key, e, &why), DiskStore::ReadStatus::Corrupt);
  EXPECT_NE(why.find("checksum"), std::string::npos) << why;
  ASSERT_TRUE(store.write(key, "Thing", 1, payload));
  fs::resize_file(p, size / 2);  // truncated
  EXPECT_EQ(store.read(key, e, &why), DiskStore::ReadStatus::Corrupt);
  EXPECT_NE(why.find("truncated"), std::string::npos) << why;
  fs::resize_file(p, 5);  // truncated inside the header
  EXPECT_EQ(store.read(key, e, &why), DiskStore::ReadStatus::Corrupt);
  std::ofstream(p, std::ios::trunc) << "definitely not a cache entry, just some text";
  EXPECT_EQ(store.read(key, e, &why), DiskStore::ReadStatus::Corrupt);
  EXPECT_NE(why.find("magic"), std::string::npos) << why;
}

TEST(Cache, CorruptValueIsAWarningAndARecompute) {
  testing::TempDir dir("cache_test");
  ASSERT_TRUE(run(dir.path()).result.ok());
  const fs::path p = x_value_file(dir.path());
  ASSERT_TRUE(fs::exists(p));
  {
    std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-1, std::ios::end);
    f.put('\x55');
  }
  testing::reset_runs();
  Outcome r = run(dir.path());
  ASSERT_TRUE(r.result.ok()) << r.result.error;
  EXPECT_EQ(x_of(r.result), 15.0);
  EXPECT_EQ(testing::runs_of("x"), 1);
  EXPECT_TRUE(any_contains(r.warnings, "checksum mismatch")) << ::testing::PrintToString(r.warnings);
  // The recompute repaired the entry.
  testing::reset_runs();
  Outcome again = run(dir.path());
  EXPECT_EQ(testing::total_runs(), 0);
  EXPECT_TRUE(again.warnings.empty());
}

TEST(Cache, TruncatedValueIsAWarningAndARecompute) {
  testing::TempDir dir("cache_test");
  ASSERT_TRUE(run(dir.path()).result.ok());
  const fs::path p = x_value_file(dir.path());
  fs::resize_file(p, fs::file_size(p) - 3);
  testing::reset_runs();
  Outcome r = run(dir.path());
  ASSERT_TRUE(r.result.ok());
  EXPECT_EQ(x_of(r.result), 15.0);
  EXPECT_EQ(testing::runs_of("x"), 1);
  EXPECT_TRUE(any_contains(r.warnings, "truncated")) << ::testing::PrintToString(r.warnings);
}

TEST(Cache, MissingValueWithMetaIsARecompute) {
  testing::TempDir dir("cache_test");
  ASSERT_TRUE(run(dir.path()).result.ok());
  fs::remove(x_value_file(dir.path()));
  Outcome r = run(dir.path());
  ASSERT_TRUE(r.result.ok());
  EXPECT_EQ(x_of(r.result), 15.0);
}

TEST(Cache, StaleTypeVersionIsARecompute) {
  testing::TempDir dir("cache_test");
  ASSERT_TRUE(run(dir.path()).result.ok());
  auto keys = compute_keys(build_graph(chain(), reg()));
  Writer w;
  Number(99.0).serialize(w);
  ASSERT_TRUE(DiskStore(dir.path()).write(value_key(keys["x"], "out"), "Number", 7, w.buffer()));
  testing::reset_runs();
  Outcome r = run(dir.path());
  ASSERT_TRUE(r.result.ok());
  EXPECT_EQ(x_of(r.result), 15.0);  // never the stale 99
  EXPECT_TRUE(any_contains(r.warnings, "Number version 7, this program writes version 1"))
      << ::testing::PrintToString(r.warnings);
}

TEST(Cache, CorruptMetaIsARecompute) {
  testing::TempDir dir("cache_test");
  ASSERT_TRUE(run(dir.path()).result.ok());
  auto keys = compute_keys(build_graph(chain(), reg()));
  std::string junk = "{\"outputs\": 5}";
  ASSERT_TRUE(DiskStore(dir.path()).write(keys["x"], "iif.node_meta", 1, {junk.begin(), junk.end()}));
  testing::reset_runs();
  Outcome r = run(dir.path());
  ASSERT_TRUE(r.result.ok());
  EXPECT_EQ(testing::runs_of("x"), 1);
  EXPECT_TRUE(any_contains(r.warnings, "malformed node meta"));
}

TEST(Cache, InterruptedWriteLeavesNoEntry) {
  testing::TempDir dir("cache_test");
  Hash128 key = hash_string("interrupted");
  pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {  // the writer dies half way through the payload
    DiskStore::mid_write_hook() = [] { ::_exit(3); };
    DiskStore(dir.path()).write(key, "Thing", 1, std::vector<unsigned char>(1 << 16, 1));
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 3);
  DiskStore store(dir.path());
  EXPECT_FALSE(store.exists(key));
  DiskStore::Entry e;
  EXPECT_EQ(store.read(key, e), DiskStore::ReadStatus::Missing);
  auto s = store.stats();
  EXPECT_EQ(s.entries, 0u);
  EXPECT_EQ(s.temp_files, 1u);  // the half-written temporary, which no reader ever sees
}

TEST(Cache, GcRemovesLeastRecentlyUsedFirst) {
  testing::TempDir dir("cache_test");
  DiskStore store(dir.path());
  std::vector<Hash128> keys;
  for (int i = 0; i < 4; ++i) {
    keys.push_back(hash_string("k" + std::to_string(i)));
    ASSERT_TRUE(store.write(keys.back(), "Thing", 1, std::vector<unsigned char>(1000, 1)));
    // Distinct, ordered use times without sleeping.
    auto t = fs::file_time_type::clock::now() - std::chrono::minutes(10 - i);
    fs::last_write_time(store.entry_path(keys.back()), t);
  }
  store.touch(keys[0]);  // k0 used just now: the most recent
  const uint64_t entry = fs::file_size(store.entry_path(keys[0]));
  auto g = store.gc(2 * entry);
  EXPECT_EQ(g.removed, 2u);
  EXPECT_EQ(g.kept, 2u);
  EXPECT_TRUE(store.exists(keys[0]));
  EXPECT_FALSE(store.exists(keys[1]));
  EXPECT_FALSE(store.exists(keys[2]));
  EXPECT_TRUE(store.exists(keys[3]));
  EXPECT_EQ(store.stats().bytes, 2 * entry);
}

TEST(Cache, HitTouchesEntries) {
  testing::TempDir dir("cache_test");
  ASSERT_TRUE(run(dir.path()).result.ok());
  const fs::path p = x_value_file(dir.path());
  auto old = fs::file_time_type::clock::now() - std::chrono::hours(5);
  fs::last_write_time(p, old);
  run(dir.path());
  EXPECT_GT(fs::last_write_time(p), old + std::chrono::hours(4));
}

TEST(Cache, SizesParseAndFormat) {
  EXPECT_EQ(parse_size("2G"), 2ull << 30);
  EXPECT_EQ(parse_size("500M"), 500ull << 20);
  EXPECT_EQ(parse_size("1.5k"), 1536u);
  EXPECT_EQ(parse_size("1234"), 1234u);
  EXPECT_EQ(parse_size("3GiB"), 3ull << 30);
  EXPECT_THROW(parse_size("lots"), std::invalid_argument);
  EXPECT_THROW(parse_size("5X"), std::invalid_argument);
  EXPECT_EQ(format_size(2048), "2.0 KiB");
}

TEST(Cache, DefaultDirFollowsXdg) {
  ::setenv("XDG_CACHE_HOME", "/tmp/xdg-test", 1);
  EXPECT_EQ(default_cache_dir(), fs::path("/tmp/xdg-test/iif"));
  ::unsetenv("XDG_CACHE_HOME");
  ::setenv("HOME", "/home/someone", 1);
  EXPECT_EQ(default_cache_dir(), fs::path("/home/someone/.cache/iif"));
}

TEST(Cache, TwoProcessesOnOneCacheBothFinishCorrectly) {
  testing::TempDir dir("cache_test");
  // Several independent tensors (a few MB each) so that both processes write the same entries
  // at the same time.
  json doc = json::parse(R"({"nodes": [], "outputs": {}})");
  for (int i = 0; i < 6; ++i) {
    std::string id = "t" + std::to_string(i);
    doc["nodes"].push_back({{"id", id}, {"type", "test.tensor"}, {"params", {{"n", 500000}, {"value", i + 1}}}});
    doc["outputs"][id] = id + ".out";
  }
  const fs::path graph = dir.path() / "g.json";
  std::ofstream(graph) << doc.dump();
  const fs::path cache = dir.path() / "cache";
  pid_t p1 = spawn({IIF_TEST_RUNNER, graph.string(), cache.string(), (dir.path() / "r1.json").string()});
  pid_t p2 = spawn({IIF_TEST_RUNNER, graph.string(), cache.string(), (dir.path() / "r2.json").string()});
  ASSERT_GT(p1, 0);
  ASSERT_GT(p2, 0);
  int s1 = 0, s2 = 0;
  ::waitpid(p1, &s1, 0);
  ::waitpid(p2, &s2, 0);
  ASSERT_TRUE(WIFEXITED(s1) && WEXITSTATUS(s1) == 0);
  ASSERT_TRUE(WIFEXITED(s2) && WEXITSTATUS(s2) == 0);
  for (const char* name : {"r1.json", "r2.json"}) {
    json r = read_json_file(dir.path() / name);
    for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(r["outputs"]["t" + std::to_string(i)].get<double>(), 500000.0 * (i + 1));
  }
  // A third run finds every entry whole.
  pid_t p3 = spawn({IIF_TEST_RUNNER, graph.string(), cache.string(), (dir.path() / "r3.json").string()});
  int s3 = 0;
  ::waitpid(p3, &s3, 0);
  ASSERT_TRUE(WIFEXITED(s3) && WEXITSTATUS(s3) == 0);
  json r3 = read_json_file(dir.path() / "r3.json");
  for (const auto& n : r3["nodes"]) EXPECT_EQ(n["status"], "cached") << n.dump();
  EXPECT_FALSE(r3.contains("warnings")) << r3.dump();
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(r3["outputs"]["t" + std::to_string(i)].get<double>(), 500000.0 * (i + 1));
  EXPECT_EQ(DiskStore(cache).stats().temp_files, 0u);
}

}  // namespace
}  // namespace iif
