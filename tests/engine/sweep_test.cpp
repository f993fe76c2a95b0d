// Sweeps: expansion (grid x swaps + named variants), validation of every variant before running,
// a shared prefix executed once, and the results table.
#include "iif/sweep.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_nodes.h"

namespace iif {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const Registry& reg() {
  static Registry r = testing::test_registry();
  return r;
}

class SweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("iif_sweep_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "graphs");
    // prefix: a, b -> s (shared by every variant); then x = scale(s)
    std::ofstream(dir_ / "graphs/base.json") << R"({
      "vars": {"base_value": 1},
      "nodes": [
        {"id": "a", "type": "test.const", "params": {"value": "${base_value}"}},
        {"id": "b", "type": "test.const", "params": {"value": 2}},
        {"id": "s", "type": "test.add", "inputs": {"a": "a.out", "b": "b.out"}},
        {"id": "x", "type": "test.scale", "inputs": {"x": "s.out"}, "params": {"factor": 1}}],
      "outputs": {"x": "x.out", "s": "s.out"}})";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write_sweep(const json& j) {
    fs::path p = dir_ / "sweep.json";
    std::ofstream(p) << j.dump();
    return p;
  }
  fs::path dir_;
};

TEST_F(SweepTest, GridAndSwapsMultiplyAndVariantsAdd) {
  json j = json::parse(R"({"base": "graphs/base.json",
    "grid": {"s.bias": [1, 2, 3]},
    "swaps": {"x": [{"type": "test.scale", "params": {"factor": 10}, "name": "scale10"}, {"type": "test.skip"}]},
    "variants": [{"name": "big", "set": {"base_value": 100}}]})");
  Sweep sw = load_sweep(write_sweep(j), reg());
  ASSERT_EQ(sw.variants.size(), 7u);
  EXPECT_EQ(sw.variants[0].name, "s.bias=1,x=scale10");
  EXPECT_EQ(sw.variants[1].name, "s.bias=1,x=test.skip");
  EXPECT_EQ(sw.variants[6].name, "big");
  EXPECT_EQ(sw.variants[6].overrides["base_value"], 100);
}

TEST_F(SweepTest, SharedPrefixRunsOnce) {
  json j = json::parse(R"({"base": "graphs/base.json", "grid": {"x.factor": [1, 2, 5]},
                           "variants": [{"name": "swapped", "swap": {"x": {"type": "test.skip"}}}]})");
  Sweep sw = load_sweep(write_sweep(j), reg());
  testing::reset_runs();
  Cache cache;
  SweepOptions opt;
  opt.cache = &cache;
  auto rows = run_sweep(sw, reg(), opt);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(testing::runs_of("a"), 1);
  EXPECT_EQ(testing::runs_of("b"), 1);
  EXPECT_EQ(testing::runs_of("s"), 1);
  EXPECT_EQ(testing::runs_of("x"), 4);  // once per variant
  EXPECT_EQ(rows[1].result.metrics.at("x.value"), 6.0);
  EXPECT_EQ(rows[2].result.metrics.at("x.value"), 15.0);
  EXPECT_EQ(rows[3].result.find("x")->status, NodeStatus::Skipped);  // the swapped node kept its wiring
  EXPECT_EQ(rows[1].result.find("s")->status, NodeStatus::Cached);

  write_sweep_results(rows, dir_ / "out");
  json res = read_json_file(dir_ / "out/results.json");
  ASSERT_EQ(res["variants"].size(), 4u);
  EXPECT_EQ(res["variants"][2]["name"], "x.factor=5");
  EXPECT_EQ(res["variants"][2]["overrides"]["x.factor"], 5);
  EXPECT_EQ(res["variants"][2]["metrics"]["x.value"], 15.0);
  EXPECT_EQ(res["variants"][2]["metrics"]["s.sum"], 3.0);  // a cached node's metric is still there
  EXPECT_TRUE(res["variants"][2]["node_seconds"].contains("s"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / res["variants"][2]["report"].get<std::string>()));
  std::ifstream csv(dir_ / "out/results.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("variant,x.factor,x,status,seconds,compute_seconds,time.a", 0), 0u) << header;
  EXPECT_NE(header.find("x.value"), std::string::npos);
  std::ifstream md(dir_ / "out/results.md");
  std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("| x.factor=5 |"), std::string::npos) << text;
}

TEST_F(SweepTest, EveryVariantIsValidatedBeforeAnythingRuns) {
  auto message = [&](const json& j) {
    try {
      load_sweep(write_sweep(j), reg());
    } catch (const GraphValidationError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string m = message(json::parse(R"({"base": "graphs/base.json", "grid": {"x.factor": [1, "oops"]},
                                          "swaps": {"x": [{"type": "test.skip"}, {"type": "test.scale"}]}})"));
  EXPECT_NE(m.find("variants[2] (x.factor=oops,x=test.skip): --set x.factor: unknown parameter of test.skip"), std::string::npos) << m;
  EXPECT_NE(m.find("(x.factor=oops,x=test.scale): --set x.factor: expected number, got \"oops\""), std::string::npos) << m;
  m = message(json::parse(R"({"base": "graphs/base.json", "swaps": {"ghost": [{"type": "test.skip"}]}})"));
  EXPECT_NE(m.find("swap ghost: no node 'ghost' in the base graph"), std::string::npos) << m;
  m = message(json::parse(R"({"base": "graphs/base.json", "swaps": {"x": [{"type": "test.nope", "extra": 1}]}})"));
  EXPECT_NE(m.find("swaps.x[0].extra: unknown key"), std::string::npos) << m;
  EXPECT_THROW(load_sweep(write_sweep({{"grid", {}}}), reg()), GraphValidationError);  // no base
  EXPECT_THROW(load_sweep(write_sweep({{"base", "graphs/base.json"}, {"outputs", {"nope"}}}), reg()), GraphValidationError);
}

TEST_F(SweepTest, OutputsSubsetAndOnly) {
  json j = json::parse(R"({"base": "graphs/base.json", "grid": {"x.factor": [1, 2]}, "outputs": ["s"]})");
  Sweep sw = load_sweep(write_sweep(j), reg());
  testing::reset_runs();
  SweepOptions opt;
  opt.only = {1};
  auto rows = run_sweep(sw, reg(), opt);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].variant, "x.factor=2");
  EXPECT_EQ(testing::runs_of("x"), 0);  // not an output of this sweep
}

}  // namespace
}  // namespace iif
