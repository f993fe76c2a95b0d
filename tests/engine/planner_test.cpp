// The planner on its own (engine/src/planner.h): given a graph, the requested outputs and the
// cache's contents, which nodes are loaded, which run and which are not needed — without running
// anything in the plan under test (the cache is filled by ordinary runs first).
#include "planner.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "iif/values.h"
#include "engine_test_util.h"
#include "test_nodes.h"

namespace iif {
namespace {

using internal::Outcome;
using internal::Plan;
using internal::RunPlan;
using nlohmann::json;

// The test nodes plus test.bad_fingerprint (a source whose fingerprint throws, like a loader
// pointed at a missing folder).
const Registry& reg() {
  static Registry r = [] {
    Registry r = testing::test_registry();
    NodeDef fp{NodeSchema("test.bad_fingerprint", 1, "a source whose fingerprint throws").output("out", "Number"),
               [](NodeContext& ctx) { ctx.output("out", std::make_shared<Number>(1.0)); }};
    fp.fingerprint = [](const json&) -> Hash128 { throw std::runtime_error("folder /nonexistent does not exist"); };
    r.add_node(std::move(fp), "test");
    return r;
  }();
  return r;
}

// a, b -> s = a + b -> x = 2 s ; a -> y = 2 a (an independent branch)
Graph diamond(std::vector<Override> overrides = {}) {
  return build_graph(json::parse(R"({
    "nodes": [
      {"id": "a", "type": "test.const", "params": {"value": 1}},
      {"id": "b", "type": "test.const", "params": {"value": 2}},
      {"id": "s", "type": "test.add", "inputs": {"a": "a.out", "b": "b.out"}},
      {"id": "x", "type": "test.scale", "inputs": {"x": "s.out"}},
      {"id": "y", "type": "test.scale", "inputs": {"x": "a.out"}}
    ],
    "outputs": {"x": "x.out", "y": "y.out"}})"),
                     reg(), overrides);
}

// Fills `cache` by running the graph for `outputs` (all when empty).
void warm(const Graph& g, Cache& cache, std::vector<std::string> outputs = {}) {
  RunOptions opt;
  opt.cache = &cache;
  opt.outputs = std::move(outputs);
  opt.log = [](const LogEvent&) {};
  ASSERT_TRUE(run_graph(g, reg(), opt).ok());
}

struct Planned {
  RunPlan plan;
  std::vector<std::string> warnings;
};

Planned plan(const Graph& g, Cache* cache, std::vector<std::string> outputs = {}, bool verify = false,
             bool fail_fast = false) {
  Planned p;
  p.plan = internal::plan_run(g, internal::requested_outputs(g, outputs), reg(), {cache, verify, fail_fast},
                              [&](std::string w) { p.warnings.push_back(std::move(w)); });
  return p;
}

// The ids of the nodes planned `what`, in graph (topological) order: "a b s".
std::string ids(const Graph& g, const RunPlan& p, Plan what) {
  std::string s;
  for (size_t i = 0; i < g.nodes.size(); ++i)
    if (p.state[i].plan == what) s += (s.empty() ? "" : " ") + g.nodes[i].id;
  return s;
}

const internal::NodeState& state(const Graph& g, const RunPlan& p, const std::string& id) {
  return p.state[g.index_of(id)];
}

TEST(Planner, WithoutCacheRunsOnlyWhatTheRequestedOutputsNeed) {
  Graph g = diamond();
  Planned p = plan(g, nullptr, {"y"});
  EXPECT_EQ(ids(g, p.plan, Plan::Run), "a y");
  EXPECT_EQ(ids(g, p.plan, Plan::Unused), "b s x");
  EXPECT_EQ(p.plan.to_run, (std::vector<size_t>{g.index_of("a"), g.index_of("y")}));
  EXPECT_FALSE(p.plan.in_closure[g.index_of("s")]);
  EXPECT_EQ(state(g, p.plan, "a").ports_needed, (std::set<std::string>{"out"}));
  EXPECT_TRUE(p.warnings.empty());
}

TEST(Planner, KeysAreTheGraphsKeys) {
  Graph g = diamond();
  Planned p = plan(g, nullptr);
  auto keys = compute_keys(g);
  for (const auto& n : g.nodes) EXPECT_EQ(state(g, p.plan, n.id).record.key, keys.at(n.id)) << n.id;
}

TEST(Planner, WarmCacheLoadsOnlyTheOutputNodesAndRunsNothing) {
  Graph g = diamond();
  Cache cache;
  warm(g, cache);
  Planned p = plan(g, &cache);
  EXPECT_EQ(ids(g, p.plan, Plan::Cached), "x y");
  EXPECT_EQ(ids(g, p.plan, Plan::Unused), "a b s");  // upstream of cached nodes: not needed
  EXPECT_TRUE(p.plan.to_run.empty());
  // Loading is part of planning: the requested ports are in hand.
  ASSERT_TRUE(state(g, p.plan, "x").values.count("out"));
  EXPECT_EQ(std::dynamic_pointer_cast<const Number>(state(g, p.plan, "x").values.at("out"))->value, 6.0);
}

TEST(Planner, PartlyWarmCacheRunsWhatIsMissingAndLoadsWhatItReads) {
  Graph g = diamond();
  Cache cache;
  warm(g, cache, {"y"});  // the cache holds a and y
  Planned p = plan(g, &cache, {"x"});
  EXPECT_EQ(ids(g, p.plan, Plan::Run), "b s x");
  EXPECT_EQ(ids(g, p.plan, Plan::Cached), "a");
  EXPECT_EQ(ids(g, p.plan, Plan::Unused), "y");
}

TEST(Planner, ChangedParameterRunsItsNodeAndWhatIsDownstream) {
  Cache cache;
  warm(diamond(), cache);
  Graph g = diamond({Override::parse("b.value=5")});
  Planned p = plan(g, &cache);
  EXPECT_EQ(ids(g, p.plan, Plan::Run), "b s x");
  EXPECT_EQ(ids(g, p.plan, Plan::Cached), "a y");  // a: read by s, which runs
}

TEST(Planner, VerifyRunsEveryNeededNodeAndKeepsTheCachedMeta) {
  Graph g = diamond();
  Cache cache;
  warm(g, cache);
  Planned p = plan(g, &cache, {}, /*verify=*/true);
  EXPECT_EQ(ids(g, p.plan, Plan::Run), "a b s x y");
  for (const auto& n : g.nodes) EXPECT_TRUE(state(g, p.plan, n.id).cached_meta) << n.id;
}

TEST(Planner, UncachedNodeAlwaysRuns) {
  Graph g = build_graph(json::parse(R"({
    "nodes": [
      {"id": "src", "type": "test.uncached_src", "params": {"value": 3}},
      {"id": "x", "type": "test.scale", "inputs": {"x": "src.out"}}
    ],
    "outputs": {"x": "x.out", "src": "src.out"}})"),
                        reg());
  Cache cache;
  warm(g, cache);
  Planned p = plan(g, &cache);
  EXPECT_EQ(ids(g, p.plan, Plan::Run), "src");
  EXPECT_EQ(ids(g, p.plan, Plan::Cached), "x");
}

TEST(Planner, UnreadableEntryIsAWarningAndTheNodeRuns) {
  testing::TempDir dir("planner");
  Graph g = diamond();
  {
    Cache cache(dir.path());
    warm(g, cache);
  }
  const Hash128 x_key = compute_keys(g).at("x");
  DiskStore store(dir.path());
  std::ofstream(store.entry_path(value_key(x_key, "out")), std::ios::binary | std::ios::trunc) << "not an entry";
  Cache cache(dir.path());  // a new process: nothing in memory
  Planned p = plan(g, &cache);
  EXPECT_EQ(ids(g, p.plan, Plan::Run), "x");
  EXPECT_EQ(ids(g, p.plan, Plan::Cached), "s y");  // s: read by x, which runs
  EXPECT_FALSE(state(g, p.plan, "x").cached_meta);
  EXPECT_TRUE(state(g, p.plan, "x").values.empty());
  ASSERT_EQ(p.warnings.size(), 1u);
  EXPECT_NE(p.warnings[0].find("node 'x' (test.scale): "), std::string::npos) << p.warnings[0];
}

// bad (fingerprint throws) -> z ; c -> w (a healthy branch)
Graph with_bad_fingerprint() {
  return build_graph(json::parse(R"({
    "nodes": [
      {"id": "bad", "type": "test.bad_fingerprint"},
      {"id": "z", "type": "test.scale", "inputs": {"x": "bad.out"}},
      {"id": "c", "type": "test.const", "params": {"value": 1}},
      {"id": "w", "type": "test.scale", "inputs": {"x": "c.out"}}
    ],
    "outputs": {"z": "z.out", "w": "w.out"}})"),
                     reg());
}

TEST(Planner, FingerprintThatThrowsBlocksItsNodeAndWhatIsDownstream) {
  Graph g = with_bad_fingerprint();
  Planned p = plan(g, nullptr);
  EXPECT_EQ(ids(g, p.plan, Plan::Blocked), "bad z");
  EXPECT_EQ(ids(g, p.plan, Plan::Run), "c w");
  EXPECT_EQ(state(g, p.plan, "bad").outcome, Outcome::Failed);
  EXPECT_EQ(state(g, p.plan, "bad").message, "fingerprint: folder /nonexistent does not exist");
  EXPECT_EQ(state(g, p.plan, "z").outcome, Outcome::Cancelled);
  EXPECT_EQ(state(g, p.plan, "z").message, "needs the output of failed node 'bad'");
  // The blocked chain is needed (to be reported) up to its failed node.
  EXPECT_EQ(state(g, p.plan, "bad").ports_needed, (std::set<std::string>{"out"}));
  EXPECT_FALSE(p.plan.fingerprint_failure);
}

TEST(Planner, FailFastStopsAtTheFirstFingerprintThatThrows) {
  Graph g = with_bad_fingerprint();
  Planned p = plan(g, nullptr, {}, false, /*fail_fast=*/true);
  ASSERT_TRUE(p.plan.fingerprint_failure);
  EXPECT_EQ(p.plan.fingerprint_failure->str(),
            "node 'bad' (test.bad_fingerprint): fingerprint: folder /nonexistent does not exist");
  EXPECT_TRUE(p.plan.to_run.empty());
}

TEST(Planner, RequestedOutputsByNameInTheOrderAsked) {
  Graph g = diamond();
  auto r = internal::requested_outputs(g, {"y", "x"});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].first, "y");
  EXPECT_EQ(r[1].second, (PortRef{"x", "out"}));
  EXPECT_EQ(internal::requested_outputs(g, {}).size(), 2u);
  try {
    internal::requested_outputs(g, {"nope", "x", "zz"});
    FAIL() << "expected a GraphValidationError";
  } catch (const GraphValidationError& e) {
    EXPECT_STREQ(e.what(),
                 "--output nope: the graph has no output 'nope' (outputs: x, y)\n"
                 "--output zz: the graph has no output 'zz' (outputs: x, y)");
  }
}

}  // namespace
}  // namespace iif
