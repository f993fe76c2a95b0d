// The executor: cache reuse, partial re-runs, concurrency, failure and cancellation, skips,
// metrics, cache policies, --verify.
#include "iif/executor.h"

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include <tbb/parallel_for.h>

#include "iif/values.h"
#include "iif/verify.h"
#include "engine_test_util.h"
#include "test_nodes.h"

namespace iif {
namespace {

using testing::number;
using testing::status;

using nlohmann::json;
namespace fs = std::filesystem;

const Registry& reg() {
  static Registry r = testing::test_registry();
  return r;
}

// a, b -> s = a + b -> x = 2 s ; a -> y = 2 a (an independent branch)
json diamond() {
  return json::parse(R"({
    "nodes": [
      {"id": "a", "type": "test.const", "params": {"value": 1}},
      {"id": "b", "type": "test.const", "params": {"value": 2}},
      {"id": "s", "type": "test.add", "inputs": {"a": "a.out", "b": "b.out"}},
      {"id": "x", "type": "test.scale", "inputs": {"x": "s.out"}},
      {"id": "y", "type": "test.scale", "inputs": {"x": "a.out"}}
    ],
    "outputs": {"x": "x.out", "y": "y.out"}})");
}

RunResult run(const json& doc, Cache* cache, std::vector<Override> o = {}, RunOptions opt = {}) {
  Graph g = build_graph(doc, reg(), o);
  opt.cache = cache;
  opt.log = [](const LogEvent&) {};
  return run_graph(g, reg(), opt);
}

TEST(Executor, ComputesOutputs) {
  testing::reset_runs();
  RunResult r = run(diamond(), nullptr);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(number(r, "x"), 6.0);
  EXPECT_EQ(number(r, "y"), 2.0);
  EXPECT_EQ(r.count(NodeStatus::Ran), 5u);
  EXPECT_EQ(r.metrics.at("s.sum"), 3.0);
  EXPECT_EQ(r.metrics.at("x.value"), 6.0);
}

TEST(Executor, SecondRunExecutesNoNode) {
  testing::TempDir dir("exec_test");
  {
    Cache cache(dir.path());
    ASSERT_TRUE(run(diamond(), &cache).ok());
  }
  testing::reset_runs();
  Cache fresh(dir.path());  // a new process: only the disk holds results
  RunResult r = run(diamond(), &fresh);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(testing::total_runs(), 0);
  EXPECT_EQ(r.count(NodeStatus::Ran), 0u);
  EXPECT_EQ(number(r, "x"), 6.0);
  EXPECT_EQ(number(r, "y"), 2.0);
  // Only the requested outputs are loaded; upstream nodes are reported from their cache meta.
  EXPECT_EQ(status(r, "x"), "cached");
  EXPECT_EQ(status(r, "s"), "cached");
  EXPECT_EQ(r.metrics.at("s.sum"), 3.0);  // metrics survive the cache
  EXPECT_EQ(fresh.memory_values(), 2u);   // x.out and y.out, nothing else deserialised
}

TEST(Executor, ChangingOneParameterRerunsThatNodeAndItsDescendants) {
  Cache cache;  // memory
  ASSERT_TRUE(run(diamond(), &cache).ok());
  testing::reset_runs();
  RunResult r = run(diamond(), &cache, {Override::parse("b.value=5")});
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(number(r, "x"), 12.0);
  EXPECT_EQ(testing::runs_of("b"), 1);
  EXPECT_EQ(testing::runs_of("s"), 1);
  EXPECT_EQ(testing::runs_of("x"), 1);
  EXPECT_EQ(testing::runs_of("a"), 0);
  EXPECT_EQ(testing::runs_of("y"), 0);
  EXPECT_EQ(status(r, "a"), "cached");  // loaded: s must run and reads it
  EXPECT_EQ(status(r, "y"), "cached");
  EXPECT_EQ(status(r, "b"), "ran");
}

TEST(Executor, KeysAreStructural) {
  Graph g1 = build_graph(diamond(), reg());
  Graph g2 = build_graph(diamond(), reg(), {Override::parse("b.value=2.0")});  // same value, other spelling
  Graph g3 = build_graph(diamond(), reg(), {Override::parse("b.value=3")});
  auto k1 = compute_keys(g1), k2 = compute_keys(g2), k3 = compute_keys(g3);
  EXPECT_EQ(k1, k2);
  EXPECT_EQ(k1["a"], k3["a"]);
  EXPECT_NE(k1["b"], k3["b"]);
  EXPECT_NE(k1["s"], k3["s"]);  // propagates to descendants
  EXPECT_EQ(k1["y"], k3["y"]);
  json seeded = diamond();
  seeded["nodes"][0]["seed"] = 9;
  EXPECT_NE(compute_keys(build_graph(seeded, reg()))["a"], k1["a"]);
}

TEST(Executor, PatternOverridesMoveOnlyTheKeysOfMatchedNodes) {
  // Overrides change params before hashing: a pattern is the same as naming each matched node.
  json two_passes = json::parse(R"({
    "nodes": [
      {"id": "crf_lighting", "type": "test.const", "params": {"value": 1}},
      {"id": "lighting", "type": "test.const", "params": {"value": 1}},
      {"id": "other", "type": "test.const", "params": {"value": 1}},
      {"id": "s", "type": "test.add", "inputs": {"a": "lighting.out", "b": "other.out"}}
    ],
    "outputs": {"s": "s.out", "c": "crf_lighting.out"}})");
  auto k0 = compute_keys(build_graph(two_passes, reg()));
  auto kp = compute_keys(build_graph(two_passes, reg(), {Override::parse("*lighting.value=4")}));
  auto ke = compute_keys(build_graph(two_passes, reg(), {Override::parse("lighting.value=4"), Override::parse("crf_lighting.value=4")}));
  EXPECT_EQ(kp, ke);
  EXPECT_NE(kp["lighting"], k0["lighting"]);
  EXPECT_NE(kp["crf_lighting"], k0["crf_lighting"]);
  EXPECT_NE(kp["s"], k0["s"]);  // downstream of a matched node
  EXPECT_EQ(kp["other"], k0["other"]);
}

TEST(Executor, OnlyRequestedOutputsRun) {
  testing::reset_runs();
  RunOptions opt;
  opt.outputs = {"y"};
  RunResult r = run(diamond(), nullptr, {}, opt);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(testing::total_runs(), 2);  // a and y
  EXPECT_EQ(r.outputs.count("x"), 0u);
  opt.outputs = {"nope"};
  EXPECT_THROW(run(diamond(), nullptr, {}, opt), GraphValidationError);
}

TEST(Executor, IndependentBranchesOverlapInTime) {
  // Two rendezvous nodes finish only when both have started: with a serial executor the first
  // would wait its full timeout and report that it saw only itself.
  testing::reset_runs();
  json d = json::parse(R"({"nodes": [
      {"id": "p", "type": "test.rendezvous", "params": {"group": "overlap", "count": 2}},
      {"id": "q", "type": "test.rendezvous", "params": {"group": "overlap", "count": 2}},
      {"id": "j", "type": "test.add", "inputs": {"a": "p.out", "b": "q.out"}}],
    "outputs": {"j": "j.out"}})");
  RunOptions opt;
  opt.threads = 2;
  RunResult r = run(d, nullptr, {}, opt);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(number(r, "j"), 4.0);  // each saw both
  const NodeRecord* p = r.find("p");
  const NodeRecord* q = r.find("q");
  const NodeRecord* j = r.find("j");
  EXPECT_LT(p->start_s, q->end_s);
  EXPECT_LT(q->start_s, p->end_s);  // the recorded intervals intersect
  EXPECT_GE(j->start_s, std::max(p->end_s, q->end_s));  // and the join waited for both
}

// Without fail_fast a failure cancels only its dependants (executor_failure_test.cpp); here w
// would wait for the cancellation that fail_fast brings.
TEST(Executor, FailFastCancelsTheRestAndNamesTheNode) {
  testing::reset_runs();
  json d = json::parse(R"({"nodes": [
      {"id": "w", "type": "test.wait_cancel"},
      {"id": "bad", "type": "test.fail", "params": {"message": "input file broken.exr is missing"}},
      {"id": "after", "type": "test.scale", "inputs": {"x": "bad.out"}},
      {"id": "j", "type": "test.add", "inputs": {"a": "w.out", "b": "after.out"}}],
    "outputs": {"j": "j.out"}})");
  RunOptions opt;
  opt.threads = 2;
  opt.fail_fast = true;
  RunResult r = run(d, nullptr, {}, opt);
  EXPECT_EQ(r.status, RunResult::Status::Failed);
  EXPECT_EQ(r.error, "node 'bad' (test.fail): input file broken.exr is missing");
  EXPECT_EQ(status(r, "w"), "cancelled");
  EXPECT_EQ(testing::runs_of("after"), 0);
  EXPECT_EQ(testing::runs_of("j"), 0);
  EXPECT_TRUE(r.outputs.empty());
}

TEST(Executor, ExternalCancelFlagStopsTheRun) {
  json d = json::parse(R"({"nodes": [{"id": "w", "type": "test.wait_cancel"}], "outputs": {"w": "w.out"}})");
  std::atomic<bool> cancel{false};
  RunOptions opt;
  opt.cancel = &cancel;
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    cancel = true;
  });
  RunResult r = run(d, nullptr, {}, opt);
  t.join();
  EXPECT_EQ(r.status, RunResult::Status::Cancelled);
  EXPECT_EQ(r.error, "cancelled");
  ASSERT_EQ(r.cancelled.size(), 1u);
  EXPECT_EQ(r.cancelled[0].reason, "the run was interrupted");
}

TEST(Executor, SigintCancels) {
  json d = json::parse(R"({"nodes": [{"id": "w", "type": "test.wait_cancel"}], "outputs": {"w": "w.out"}})");
  install_sigint_handler();
  std::thread t([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ::raise(SIGINT);
  });
  RunResult r = run(d, nullptr);
  t.join();
  interrupt_flag() = false;
  EXPECT_EQ(r.status, RunResult::Status::Cancelled);
}

TEST(Executor, SigtermCancelsLikeSigint) {  // scancel, a Slurm time limit
  json d = json::parse(R"({"nodes": [{"id": "w", "type": "test.wait_cancel"}], "outputs": {"w": "w.out"}})");
  install_sigint_handler();
  std::thread t([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ::raise(SIGTERM);
  });
  RunResult r = run(d, nullptr);
  t.join();
  interrupt_flag() = false;
  EXPECT_EQ(r.status, RunResult::Status::Cancelled);
  ASSERT_EQ(r.cancelled.size(), 1u);
  EXPECT_EQ(r.cancelled[0].reason, "the run was interrupted");
}

TEST(Executor, SkipIsReportedAndCached) {
  Cache cache;
  json d = json::parse(R"({"nodes": [
      {"id": "a", "type": "test.const", "params": {"value": 4}},
      {"id": "k", "type": "test.skip", "inputs": {"x": "a.out"}}],
    "outputs": {"k": "k.out"}})");
  RunResult r = run(d, &cache);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(status(r, "k"), "skipped");
  EXPECT_EQ(r.find("k")->reason, "nothing to do for this input");
  EXPECT_EQ(number(r, "k"), 4.0);
  RunResult again = run(d, &cache);
  EXPECT_EQ(status(again, "k"), "skipped");
  EXPECT_TRUE(again.find("k")->from_cache);
  EXPECT_EQ(again.count(NodeStatus::Ran), 0u);
}

TEST(Executor, CachePolicies) {
  testing::TempDir dir("exec_test");
  json d = json::parse(R"({"nodes": [
      {"id": "m", "type": "test.memory_src", "params": {"value": 1}},
      {"id": "u", "type": "test.uncached_src", "params": {"value": 2}},
      {"id": "s", "type": "test.add", "inputs": {"a": "m.out", "b": "u.out"}}],
    "outputs": {"s": "s.out", "m": "m.out", "u": "u.out"}})");
  Cache cache(dir.path());
  ASSERT_TRUE(run(d, &cache).ok());
  testing::reset_runs();
  RunResult same = run(d, &cache);  // same process: memory holds m, nothing holds u
  EXPECT_EQ(testing::runs_of("m"), 0);
  EXPECT_EQ(testing::runs_of("u"), 1);
  EXPECT_EQ(testing::runs_of("s"), 0);
  testing::reset_runs();
  Cache fresh(dir.path());  // another process: m is not on disk, s is
  RunResult r = run(d, &fresh);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(testing::runs_of("m"), 1);
  EXPECT_EQ(testing::runs_of("s"), 0);
  EXPECT_EQ(number(r, "s"), 3.0);
}

TEST(Executor, VerifyReportsNodesThatForgotToBumpTheirVersion) {
  Cache cache;
  json d = json::parse(R"({"nodes": [{"id": "u", "type": "test.unstable"}, {"id": "a", "type": "test.const"}],
                           "outputs": {"u": "u.out", "a": "a.out"}})");
  ASSERT_TRUE(run(d, &cache).ok());
  RunOptions opt;
  opt.verify = true;
  RunResult r = run(d, &cache, {}, opt);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.count(NodeStatus::Ran), 2u);
  ASSERT_EQ(r.verify_mismatches.size(), 1u);
  EXPECT_NE(r.verify_mismatches[0].find("node 'u' (test.unstable) version 1: output 'out' differs"), std::string::npos);
}

// A report's timing fields change every run: --verify ignores them, and only them.
TEST(Executor, VerifyIgnoresTimingFieldsOfJsonOutputs) {
  Cache cache;
  json d = json::parse(R"({"nodes": [{"id": "t", "type": "test.timed_report"},
                                     {"id": "u", "type": "test.timed_report", "params": {"unstable": true}}],
                           "outputs": {"t": "t.report", "u": "u.report"}})");
  ASSERT_TRUE(run(d, &cache).ok());
  RunOptions opt;
  opt.verify = true;
  RunResult r = run(d, &cache, {}, opt);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.count(NodeStatus::Ran), 2u);
  ASSERT_EQ(r.verify_mismatches.size(), 1u);
  EXPECT_NE(r.verify_mismatches[0].find("node 'u' (test.timed_report) version 1: output 'report' differs"), std::string::npos)
      << r.verify_mismatches[0];
}

TEST(Verify, TimingNamesAndHash) {
  for (const char* yes : {"seconds", "seconds_total", "seconds_render", "solve_seconds", "compute_seconds"})
    EXPECT_TRUE(is_timing_name(yes)) << yes;
  for (const char* no : {"secondsx", "seconds_", "_seconds", "time", "psnr", "xseconds", "views"}) EXPECT_FALSE(is_timing_name(no)) << no;
  Json a(json{{"psnr", 30}, {"seconds_total", 1.0}, {"objects", {{{"id", 1}, {"fit_seconds", 3}}}}});
  Json b(json{{"psnr", 30}, {"seconds_total", 9.0}, {"objects", {{{"id", 1}, {"fit_seconds", 4}}}}});
  Json c(json{{"psnr", 31}, {"seconds_total", 1.0}, {"objects", {{{"id", 1}, {"fit_seconds", 3}}}}});
  EXPECT_NE(a.content_hash(), b.content_hash());
  EXPECT_EQ(verify_hash(a), verify_hash(b));
  EXPECT_NE(verify_hash(a), verify_hash(c));
  Number one(1), two(2);  // other types: their content hash
  EXPECT_EQ(verify_hash(one), one.content_hash());
  EXPECT_NE(verify_hash(one), verify_hash(two));
}

TEST(Executor, NoCacheRunsEverythingEveryTime) {
  testing::reset_runs();
  run(diamond(), nullptr);
  run(diamond(), nullptr);
  EXPECT_EQ(testing::total_runs(), 10);
}

TEST(Executor, WritesOutputs) {
  testing::TempDir dir("exec_test");
  json d = json::parse(R"({"nodes": [{"id": "f", "type": "test.files", "params": {"name": "sub/out.txt", "text": "abc"}},
                                     {"id": "a", "type": "test.const", "params": {"value": 1.5}}],
                           "outputs": {"files": "f.files", "summary": "f.summary", "a": "a.out"}})");
  RunResult r = run(d, nullptr);
  ASSERT_TRUE(r.ok());
  auto written = write_outputs(r, dir.path());
  EXPECT_EQ(written.size(), 3u);
  std::ifstream f(dir.path() / "sub/out.txt");
  std::string text;
  f >> text;
  EXPECT_EQ(text, "abc");
  EXPECT_EQ(read_json_file(dir.path() / "summary.json")["bytes"], 3);
  EXPECT_EQ(read_json_file(dir.path() / "a.json"), json(1.5));
}

}  // namespace
}  // namespace iif

namespace iif {
namespace {

// A node whose parallel loop is cut short by the cancellation of a failing sibling (fail_fast)
// must not have its partial result cached.
TEST(Executor, PartialResultsOfCancelledNodesAreNotCached) {
  Registry r = testing::test_registry();
  std::atomic<bool> started{false};
  r.add_node({NodeSchema("test.parallel_sum", 1, "sums 1 over a long parallel loop").output("out", "Number"),
              [&started](NodeContext& ctx) {
                std::atomic<long> n{0};
                tbb::parallel_for(0L, 400000L, [&](long) {
                  started = true;
                  std::this_thread::sleep_for(std::chrono::microseconds(20));
                  ++n;
                });
                ctx.output("out", std::make_shared<Number>(static_cast<double>(n)));
              }},
             "test");
  r.add_node({NodeSchema("test.fail_after_start", 1, "fails once the loop runs").output("out", "Number"),
              [&started](NodeContext&) {
                while (!started) std::this_thread::yield();
                throw NodeError("late failure");
              }},
             "test");
  Graph g = build_graph(nlohmann::json::parse(R"({"nodes": [{"id": "p", "type": "test.parallel_sum"},
                                                            {"id": "f", "type": "test.fail_after_start"}],
                                                 "outputs": {"p": "p.out", "f": "f.out"}})"),
                        r);
  Cache cache;
  RunOptions opt;
  opt.cache = &cache;
  opt.threads = 2;
  opt.fail_fast = true;
  opt.log = [](const LogEvent&) {};
  RunResult res = run_graph(g, r, opt);
  EXPECT_EQ(res.status, RunResult::Status::Failed);
  EXPECT_EQ(res.error, "node 'f' (test.fail_after_start): late failure");
  EXPECT_EQ(cache.memory_values(), 0u);  // p's cut-short sum was not stored
  EXPECT_EQ(res.find("p")->status, NodeStatus::Cancelled);
}

}  // namespace
}  // namespace iif
