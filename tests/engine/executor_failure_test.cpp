// Keep going when a node fails: a failure cancels only the nodes that need its outputs, the other
// branches run and are cached, the result lists every failure / cancelled node / missing output,
// and a re-run computes only what is missing. fail_fast and interrupts still cancel everything.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include "iif/executor.h"
#include "iif/report.h"
#include "iif/values.h"
#include "engine_test_util.h"
#include "test_nodes.h"

namespace iif {
namespace {

using testing::number;
using testing::status;

using nlohmann::json;
namespace fs = std::filesystem;

// Whether test.flaky fails; a process-wide switch rather than a parameter, so that flipping it
// keeps the node's cache key (a fixed bug, not a changed input).
std::atomic<bool> g_flaky_fails{true};
std::atomic<int> g_flaky_runs{0};

// The test nodes plus test.flaky (x * 10, or throws while g_flaky_fails) and test.bad_fingerprint
// (a source whose fingerprint throws, like a loader pointed at a missing folder).
const Registry& reg() {
  static Registry r = [] {
    Registry r = testing::test_registry();
    r.add_node({NodeSchema("test.flaky", 1, "x * 10, or throws while the test says so")
                    .input("x", "Number")
                    .output("out", "Number"),
                [](NodeContext& ctx) {
                  ++g_flaky_runs;
                  if (g_flaky_fails) throw NodeError("flaky failure");
                  ctx.output("out", std::make_shared<Number>(ctx.require<Number>("x")->value * 10));
                }},
               "test");
    NodeDef fp{NodeSchema("test.bad_fingerprint", 1, "a source whose fingerprint throws").output("out", "Number"),
               [](NodeContext& ctx) { ctx.output("out", std::make_shared<Number>(1.0)); }};
    fp.fingerprint = [](const json&) -> Hash128 { throw std::runtime_error("folder /nonexistent does not exist"); };
    r.add_node(std::move(fp), "test");
    return r;
  }();
  return r;
}

RunResult run(const json& doc, Cache* cache, RunOptions opt = {}) {
  Graph g = build_graph(doc, reg());
  opt.cache = cache;
  opt.log = [](const LogEvent&) {};
  return run_graph(g, reg(), opt);
}

// a -> y = 2a -> e = y + b   (an independent branch: evaluation, exports)
// a -> f = flaky(a) -> c = 2f -> d = c + a   (f fails; c and d need it)
json two_branches() {
  return json::parse(R"({"nodes": [
      {"id": "a", "type": "test.const", "params": {"value": 1}},
      {"id": "b", "type": "test.const", "params": {"value": 2}},
      {"id": "y", "type": "test.scale", "inputs": {"x": "a.out"}},
      {"id": "e", "type": "test.add", "inputs": {"a": "y.out", "b": "b.out"}},
      {"id": "f", "type": "test.flaky", "inputs": {"x": "a.out"}},
      {"id": "c", "type": "test.scale", "inputs": {"x": "f.out"}},
      {"id": "d", "type": "test.add", "inputs": {"a": "c.out", "b": "a.out"}}],
    "outputs": {"e": "e.out", "d": "d.out", "y": "y.out"}})");
}

TEST(KeepGoing, AFailureCancelsOnlyItsDependantsAndTheRerunComputesOnlyThem) {
  testing::TempDir dir("failure_test");
  testing::reset_runs();
  g_flaky_fails = true;
  g_flaky_runs = 0;
  {
    Cache cache(dir.path());
    RunOptions opt;
    opt.threads = 2;
    RunResult r = run(two_branches(), &cache, opt);
    EXPECT_EQ(r.status, RunResult::Status::Failed);
    EXPECT_FALSE(r.ok());
    ASSERT_EQ(r.failures.size(), 1u);
    EXPECT_EQ(r.failures[0].node, "f");
    EXPECT_EQ(r.failures[0].type, "test.flaky");
    EXPECT_EQ(r.failures[0].message, "flaky failure");
    EXPECT_EQ(r.error, "node 'f' (test.flaky): flaky failure");
    // The dependants, direct and transitive, are cancelled and name the failed node.
    ASSERT_EQ(r.cancelled.size(), 2u);
    EXPECT_EQ(r.cancelled[0].node, "c");
    EXPECT_EQ(r.cancelled[1].node, "d");
    for (const auto& c : r.cancelled) EXPECT_EQ(c.reason, "needs the output of failed node 'f'");
    EXPECT_EQ(g_flaky_runs, 1);
    EXPECT_EQ(testing::runs_of("c"), 0);
    EXPECT_EQ(testing::runs_of("d"), 0);
    // The independent branch ran and its outputs are returned.
    EXPECT_EQ(status(r, "y"), "ran");
    EXPECT_EQ(status(r, "e"), "ran");
    EXPECT_EQ(status(r, "f"), "failed");
    EXPECT_EQ(status(r, "c"), "cancelled");
    EXPECT_EQ(r.find("f")->reason, "flaky failure");
    EXPECT_EQ(number(r, "e"), 4.0);
    EXPECT_EQ(number(r, "y"), 2.0);
    EXPECT_EQ(r.outputs.count("d"), 0u);
    ASSERT_EQ(r.missing_outputs.size(), 1u);
    EXPECT_EQ(r.missing_outputs.at("d"), "node 'd' was cancelled: needs the output of failed node 'f'");
    EXPECT_EQ(r.metrics.at("e.sum"), 4.0);
    EXPECT_EQ(r.metrics.count("d.sum"), 0u);

    // The report says the same.
    json j = report_json(r);
    EXPECT_EQ(j["status"], "failed");
    EXPECT_EQ(j["failures"], json::parse(R"([{"node": "f", "type": "test.flaky", "message": "flaky failure"}])"));
    ASSERT_EQ(j["cancelled"].size(), 2u);
    EXPECT_EQ(j["cancelled"][1]["node"], "d");
    EXPECT_EQ(j["cancelled"][1]["reason"], "needs the output of failed node 'f'");
    EXPECT_EQ(j["missing_outputs"]["d"], "node 'd' was cancelled: needs the output of failed node 'f'");
    std::string table = summary_table(r);
    EXPECT_NE(table.find("1 failed, 2 cancelled"), std::string::npos) << table;
    EXPECT_NE(table.find("(flaky failure)"), std::string::npos) << table;
  }

  // The fix (same inputs, same key): a new process runs only the failed node and its dependants.
  g_flaky_fails = false;
  testing::reset_runs();
  g_flaky_runs = 0;
  Cache fresh(dir.path());
  RunResult again = run(two_branches(), &fresh);
  ASSERT_TRUE(again.ok()) << again.error;
  EXPECT_TRUE(again.failures.empty());
  EXPECT_TRUE(again.cancelled.empty());
  EXPECT_TRUE(again.missing_outputs.empty());
  EXPECT_EQ(g_flaky_runs, 1);
  EXPECT_EQ(testing::runs_of("c"), 1);
  EXPECT_EQ(testing::runs_of("d"), 1);
  EXPECT_EQ(testing::total_runs(), 2);  // c and d of the test nodes; a, b, y, e came from the cache
  EXPECT_EQ(status(again, "f"), "ran");
  EXPECT_EQ(status(again, "a"), "cached");
  EXPECT_EQ(status(again, "e"), "cached");
  EXPECT_EQ(again.count(NodeStatus::Ran), 3u);  // f, c, d
  EXPECT_EQ(number(again, "d"), 21.0);          // (10 a) * 2 + a
  EXPECT_EQ(number(again, "e"), 4.0);
  g_flaky_fails = true;
}

TEST(KeepGoing, AFailingLeafLeavesEverythingElseRunAndCached) {
  Cache cache;
  testing::reset_runs();
  json d = json::parse(R"({"nodes": [
      {"id": "a", "type": "test.const", "params": {"value": 3}},
      {"id": "x", "type": "test.scale", "inputs": {"x": "a.out"}},
      {"id": "export", "type": "test.fail", "inputs": {"x": "x.out"}, "params": {"message": "disk full"}}],
    "outputs": {"x": "x.out", "export": "export.out"}})");
  RunResult r = run(d, &cache);
  EXPECT_EQ(r.status, RunResult::Status::Failed);
  EXPECT_EQ(r.error, "node 'export' (test.fail): disk full");
  EXPECT_TRUE(r.cancelled.empty());
  EXPECT_EQ(number(r, "x"), 6.0);
  EXPECT_EQ(r.missing_outputs.at("export"), "node 'export' failed");
  testing::reset_runs();
  RunResult again = run(d, &cache);
  EXPECT_EQ(again.status, RunResult::Status::Failed);
  EXPECT_EQ(testing::runs_of("export"), 1);  // still failing: tried again
  EXPECT_EQ(testing::total_runs(), 1);       // everything else from the cache
  EXPECT_EQ(status(again, "x"), "cached");
}

TEST(KeepGoing, EveryFailureIsListedAndAJoinNamesBoth) {
  json d = json::parse(R"({"nodes": [
      {"id": "p", "type": "test.fail", "params": {"message": "first"}},
      {"id": "q", "type": "test.fail", "params": {"message": "second"}},
      {"id": "j", "type": "test.add", "inputs": {"a": "p.out", "b": "q.out"}},
      {"id": "k", "type": "test.const", "params": {"value": 5}}],
    "outputs": {"j": "j.out", "k": "k.out"}})");
  RunResult r = run(d, nullptr);
  EXPECT_EQ(r.status, RunResult::Status::Failed);
  ASSERT_EQ(r.failures.size(), 2u);
  EXPECT_EQ(r.failures[0].str(), "node 'p' (test.fail): first");
  EXPECT_EQ(r.failures[1].str(), "node 'q' (test.fail): second");
  EXPECT_EQ(r.error, "2 nodes failed: node 'p' (test.fail): first; node 'q' (test.fail): second");
  ASSERT_EQ(r.cancelled.size(), 1u);
  EXPECT_EQ(r.cancelled[0].reason, "needs the outputs of failed nodes 'p', 'q'");
  EXPECT_EQ(number(r, "k"), 5.0);
}

TEST(KeepGoing, FailFastCancelsEverythingElse) {
  // w only ends when the run is cancelled: with fail_fast, bad's failure must do that.
  testing::reset_runs();
  json d = json::parse(R"({"nodes": [
      {"id": "w", "type": "test.wait_cancel"},
      {"id": "bad", "type": "test.fail", "params": {"message": "input file broken.exr is missing"}},
      {"id": "after", "type": "test.scale", "inputs": {"x": "bad.out"}},
      {"id": "wy", "type": "test.scale", "inputs": {"x": "w.out"}}],
    "outputs": {"after": "after.out", "wy": "wy.out"}})");
  RunOptions opt;
  opt.threads = 2;
  opt.fail_fast = true;
  RunResult r = run(d, nullptr, opt);
  EXPECT_EQ(r.status, RunResult::Status::Failed);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_EQ(r.error, "node 'bad' (test.fail): input file broken.exr is missing");
  EXPECT_EQ(testing::runs_of("after"), 0);
  EXPECT_EQ(testing::runs_of("wy"), 0);
  EXPECT_EQ(status(r, "w"), "cancelled");  // the independent branch did not finish
  EXPECT_EQ(r.find("w")->reason, "fail-fast: the run stopped when node 'bad' failed");
  EXPECT_EQ(status(r, "wy"), "cancelled");
  EXPECT_EQ(status(r, "after"), "cancelled");
  EXPECT_EQ(r.cancelled.size(), 3u);
  EXPECT_TRUE(r.outputs.empty());
  EXPECT_EQ(r.missing_outputs.size(), 2u);
}

TEST(KeepGoing, AnInterruptStillCancelsEverything) {
  // A failure plus an independent node that runs until cancelled: without fail_fast only the
  // cancel flag ends it, and then every unfinished node is cancelled, not just dependants.
  testing::reset_runs();
  json d = json::parse(R"({"nodes": [
      {"id": "w", "type": "test.wait_cancel"},
      {"id": "wy", "type": "test.scale", "inputs": {"x": "w.out"}},
      {"id": "bad", "type": "test.fail"}],
    "outputs": {"wy": "wy.out", "bad": "bad.out"}})");
  std::atomic<bool> cancel{false};
  RunOptions opt;
  opt.threads = 2;
  opt.cancel = &cancel;
  std::thread t([&] {
    while (testing::runs_of("bad") == 0) std::this_thread::yield();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    cancel = true;
  });
  RunResult r = run(d, nullptr, opt);
  t.join();
  EXPECT_EQ(r.status, RunResult::Status::Failed);  // a failure outranks the interrupt
  EXPECT_EQ(status(r, "bad"), "failed");
  EXPECT_EQ(status(r, "w"), "cancelled");
  EXPECT_EQ(r.find("w")->reason, "the run was interrupted");
  EXPECT_EQ(status(r, "wy"), "cancelled");
  EXPECT_EQ(testing::runs_of("wy"), 0);

  // Without a failure the status is cancelled.
  cancel = false;
  json only_wait = json::parse(R"({"nodes": [{"id": "w", "type": "test.wait_cancel"},
                                             {"id": "wy", "type": "test.scale", "inputs": {"x": "w.out"}}],
                                  "outputs": {"wy": "wy.out"}})");
  std::thread t2([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    cancel = true;
  });
  RunResult c = run(only_wait, nullptr, opt);
  t2.join();
  EXPECT_EQ(c.status, RunResult::Status::Cancelled);
  EXPECT_EQ(c.error, "cancelled");
  EXPECT_TRUE(c.failures.empty());
  ASSERT_EQ(c.cancelled.size(), 2u);
  EXPECT_EQ(c.cancelled[1].node, "wy");
  EXPECT_EQ(c.cancelled[1].reason, "the run was interrupted");
  EXPECT_EQ(c.missing_outputs.at("wy"), "node 'wy' was cancelled: the run was interrupted");
}

TEST(KeepGoing, AFingerprintFailureBlocksOnlyItsDownstream) {
  json d = json::parse(R"({"nodes": [
      {"id": "scene", "type": "test.bad_fingerprint"},
      {"id": "use", "type": "test.scale", "inputs": {"x": "scene.out"}},
      {"id": "k", "type": "test.const", "params": {"value": 7}},
      {"id": "join", "type": "test.add", "inputs": {"a": "use.out", "b": "k.out"}},
      {"id": "alone", "type": "test.scale", "inputs": {"x": "k.out"}}],
    "outputs": {"join": "join.out", "alone": "alone.out"}})");
  testing::reset_runs();
  RunResult r = run(d, nullptr);
  EXPECT_EQ(r.status, RunResult::Status::Failed);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_EQ(r.error, "node 'scene' (test.bad_fingerprint): fingerprint: folder /nonexistent does not exist");
  ASSERT_EQ(r.cancelled.size(), 2u);
  EXPECT_EQ(r.cancelled[0].node, "use");
  EXPECT_EQ(r.cancelled[1].node, "join");
  EXPECT_EQ(r.cancelled[1].reason, "needs the output of failed node 'scene'");
  EXPECT_EQ(number(r, "alone"), 14.0);
  EXPECT_EQ(testing::runs_of("join"), 0);
  EXPECT_EQ(r.missing_outputs.count("join"), 1u);

  RunOptions opt;
  opt.fail_fast = true;
  testing::reset_runs();
  RunResult fast = run(d, nullptr, opt);
  EXPECT_EQ(fast.status, RunResult::Status::Failed);
  EXPECT_EQ(fast.error, r.error);
  EXPECT_EQ(testing::total_runs(), 0);  // nothing ran
}

}  // namespace
}  // namespace iif
