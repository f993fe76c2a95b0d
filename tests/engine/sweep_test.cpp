// Sweeps: expansion (grid x swaps + named variants), validation of every variant before running,
// a shared prefix executed once, and the results table.
#include "iif/sweep.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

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

// ${sweep_dir} in a sweep's common sets, grid values and variants is the sweep file's folder,
// in nested arrays and objects too; the base graph's own variables are left to the graph.
TEST_F(SweepTest, SweepDirIsTheSweepFilesFolder) {
  std::ofstream(dir_ / "graphs/typed.json") << R"({"vars": {"p": "unset"},
      "nodes": [{"id": "t", "type": "test.typed", "params": {"path": "${p}"}}], "outputs": {"out": "t.out"}})";
  json j = json::parse(R"({"base": "graphs/typed.json",
    "set": {"t.extra": {"files": ["${sweep_dir}/a", "x"]}},
    "grid": {"p": ["${sweep_dir}/grid"]},
    "variants": [{"name": "v", "set": {"p": "${sweep_dir}/v/${sweep_dir}"}}]})");
  Sweep sw = load_sweep(write_sweep(j), reg());
  ASSERT_EQ(sw.variants.size(), 2u);
  const std::string dir = dir_.string();
  Graph grid = build_variant_graph(sw, sw.variants[0], reg());
  EXPECT_EQ(grid.find("t")->params["path"], dir + "/grid");
  EXPECT_EQ(grid.find("t")->params["extra"]["files"], json::array({dir + "/a", "x"}));
  Graph named = build_variant_graph(sw, sw.variants[1], reg());
  EXPECT_EQ(named.find("t")->params["path"], dir + "/v/" + dir);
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
  // An empty list of swaps is an error, not an axis of no values (that read past its end).
  m = message(json::parse(R"({"base": "graphs/base.json", "grid": {"x.factor": [1, 2]}, "swaps": {"x": []}})"));
  EXPECT_EQ(m, "swaps.x: expected at least one swap");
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

// The factor and bias a variant's graph ends up with.
std::pair<double, double> factor_bias(const Sweep& sw, size_t i) {
  Graph g = build_variant_graph(sw, sw.variants[i], reg());
  return {g.find("x")->params["factor"].get<double>(), g.find("s")->params["bias"].get<double>()};
}

TEST_F(SweepTest, SetFilesRelativeToTheSweepFileInPrecedenceOrder) {
  fs::create_directories(dir_ / "sets");
  fs::create_directories(dir_ / "sweeps");
  std::ofstream(dir_ / "sets/common.json") << R"({"doc": "shared", "x.factor": 3, "s.bias": 1, "base_value": 4})";
  std::ofstream(dir_ / "sets/more.json") << R"({"s.bias": 5})";
  std::ofstream(dir_ / "sets/variant.json") << R"({"x.factor": 7})";
  // In a subfolder, so that paths relative to the sweep file differ from paths relative to dir_.
  fs::path file = dir_ / "sweeps/s.sweep.json";
  std::ofstream(file) << R"({"base": "../graphs/base.json",
    "set_files": ["../sets/common.json", "../sets/more.json"],
    "set": {"s.bias": 2},
    "variants": [{"name": "files"},
                 {"name": "variant file", "set_files": ["../sets/variant.json"]},
                 {"name": "variant file and set", "set_files": ["../sets/variant.json"], "set": {"x.factor": 8}}]})";
  Sweep sw = load_sweep(file, reg());
  ASSERT_EQ(sw.variants.size(), 3u);
  // sweep set_files (later file wins) < sweep "set" < variant set_files < variant "set"
  EXPECT_EQ(factor_bias(sw, 0), std::make_pair(3.0, 2.0));
  EXPECT_EQ(factor_bias(sw, 1), std::make_pair(7.0, 2.0));
  EXPECT_EQ(factor_bias(sw, 2), std::make_pair(8.0, 2.0));
  EXPECT_EQ(build_variant_graph(sw, sw.variants[0], reg()).find("a")->params["value"], json(4.0));  // a variable
  // A variant's set files are what differs, so they are in its row of the table.
  EXPECT_EQ(sw.variants[1].overrides["x.factor"], 7);
  EXPECT_FALSE(sw.variants[0].overrides.contains("x.factor"));  // common: not a column
  // The command line (--set-file, then --set) comes last of all.
  Sweep cli = load_sweep(file, reg(), {Override::parse("x.factor=9"), Override::parse("s.bias=6")});
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(factor_bias(cli, i), std::make_pair(9.0, 6.0)) << i;
  // Without the common "set", the second set file beats the first.
  std::ofstream(file) << R"({"base": "../graphs/base.json", "set_files": ["../sets/common.json", "../sets/more.json"]})";
  EXPECT_EQ(factor_bias(load_sweep(file, reg()), 0), std::make_pair(3.0, 5.0));
}

TEST_F(SweepTest, SetFileErrorsNameTheFileAndTheKey) {
  auto message = [&](const json& j) {
    try {
      load_sweep(write_sweep(j), reg());
    } catch (const GraphValidationError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string missing = (dir_ / "nope.json").string();
  std::string m = message({{"base", "graphs/base.json"}, {"set_files", {"nope.json"}}});
  EXPECT_NE(m.find("set_files[0]: set file " + missing + ": cannot open file"), std::string::npos) << m;
  m = message(json::parse(R"({"base": "graphs/base.json", "variants": [{"name": "v", "set_files": ["nope.json"]}]})"));
  EXPECT_NE(m.find("variants[0].set_files[0]: set file " + missing + ": cannot open file"), std::string::npos) << m;
  m = message({{"base", "graphs/base.json"}, {"set_files", "sets.json"}});
  EXPECT_NE(m.find("set_files: expected an array of set file paths"), std::string::npos) << m;
  std::ofstream(dir_ / "bad.json") << "{nope";
  m = message({{"base", "graphs/base.json"}, {"set_files", {"bad.json"}}});
  EXPECT_NE(m.find("set_files[0]: set file " + (dir_ / "bad.json").string() + ": invalid JSON"), std::string::npos) << m;
  std::ofstream(dir_ / "typo.json") << R"({"x.factr": 2, "*z*.factor": 1})";
  m = message(json::parse(R"({"base": "graphs/base.json", "grid": {"x.factor": [1, 2]}, "set_files": ["typo.json"]})"));
  const std::string at = "set file " + (dir_ / "typo.json").string() + ": ";
  EXPECT_NE(m.find("variants[0] (x.factor=1): " + at + "x.factr: unknown parameter of test.scale"), std::string::npos) << m;
  EXPECT_NE(m.find("variants[1] (x.factor=2): " + at + "*z*.factor: the pattern '*z*' matches no node id"), std::string::npos) << m;
  m = message(json::parse(R"({"base": "graphs/base.json", "variants": [{"name": "v", "sets": {}}]})"));
  EXPECT_NE(m.find("variants[0].sets: unknown key"), std::string::npos) << m;
}

TEST_F(SweepTest, PatternKeysInASweep) {
  json j = json::parse(R"({"base": "graphs/base.json", "set": {"a.value": 1, "a*.value": 10, "*b.value": 20},
                           "grid": {"*x.factor": [3]}})");
  Sweep sw = load_sweep(write_sweep(j), reg());
  Graph g = build_variant_graph(sw, sw.variants[0], reg());
  EXPECT_EQ(g.find("a")->params["value"], json(1.0));  // the exact key of the same "set" wins
  EXPECT_EQ(g.find("b")->params["value"], json(20.0));
  EXPECT_EQ(g.find("x")->params["factor"], json(3.0));
  EXPECT_EQ(sw.variants[0].name, "*x.factor=3");
}

// A Slurm sweep: every variant runs alone (`--variant k --out DIR/tasks/k`, in another process)
// and the collected table must equal a local sweep's: same rows, order, metrics and node keys;
// a failed variant keeps its failure; a variant without a result is a "missing" row.
TEST_F(SweepTest, VariantsRunAloneCollectIntoTheLocalTable) {
  json j = json::parse(R"({"base": "graphs/base.json", "grid": {"x.factor": [1, 2]},
                           "variants": [{"name": "broken", "swap": {"x": {"type": "test.fail", "params": {"message": "boom"}}}},
                                        {"name": "never ran"}]})");
  Sweep sw = load_sweep(write_sweep(j), reg());
  Cache local_cache;
  SweepOptions opt;
  opt.cache = &local_cache;
  auto local = run_sweep(sw, reg(), opt);
  ASSERT_EQ(local.size(), 4u);

  Cache shared(dir_ / "cache");
  for (size_t k = 0; k < 3; ++k) {  // "never ran" is never run
    SweepOptions one;
    one.cache = &shared;
    one.only = {k};
    write_sweep_results(run_sweep(sw, reg(), one), dir_ / "tasks" / std::to_string(k));
  }
  std::vector<SweepRow> collected;
  for (size_t k = 0; k < sw.variants.size(); ++k) {
    std::string why;
    auto row = read_variant_result(dir_ / "tasks" / std::to_string(k), sw.variants[k], &why);
    if (k == 3) {
      EXPECT_FALSE(row);
      EXPECT_NE(why.find("results.json"), std::string::npos) << why;
      collected.push_back({sw.variants[k].name, sw.variants[k].overrides, {}, "never started"});
      continue;
    }
    ASSERT_TRUE(row) << why;
    collected.push_back(std::move(*row));
  }
  // Another variant's folder is not this variant's result.
  EXPECT_FALSE(read_variant_result(dir_ / "tasks/0", sw.variants[1]));

  json a = sweep_results_json(local)["variants"], b = sweep_results_json(collected)["variants"];
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(a[k]["name"], b[k]["name"]);
    EXPECT_EQ(a[k]["overrides"], b[k]["overrides"]);
    EXPECT_EQ(a[k]["status"], b[k]["status"]);
    EXPECT_EQ(a[k]["metrics"], b[k]["metrics"]) << k;
    ASSERT_EQ(local[k].result.nodes.size(), collected[k].result.nodes.size());
    for (size_t n = 0; n < local[k].result.nodes.size(); ++n) {
      EXPECT_EQ(local[k].result.nodes[n].id, collected[k].result.nodes[n].id);
      EXPECT_EQ(local[k].result.nodes[n].key, collected[k].result.nodes[n].key);
      EXPECT_EQ(local[k].result.nodes[n].metrics, collected[k].result.nodes[n].metrics);
    }
  }
  EXPECT_EQ(b[2]["status"], "failed");
  ASSERT_EQ(collected[2].result.failures.size(), 1u);
  EXPECT_EQ(collected[2].result.failures[0].message, local[2].result.failures[0].message);
  EXPECT_EQ(b[3]["status"], "missing");
  EXPECT_EQ(b[3]["error"], "never started");

  write_sweep_results(collected, dir_ / "out");
  std::ifstream md(dir_ / "out/results.md");
  std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("| never ran |  |  | missing |"), std::string::npos) << text;
  EXPECT_NE(text.find("- never ran: no result: never started"), std::string::npos) << text;
  EXPECT_NE(text.find("boom"), std::string::npos);
  // The CSV has the same columns as the local sweep's.
  std::istringstream local_csv(sweep_results_csv(local)), collected_csv(sweep_results_csv(collected));
  std::string h1, h2;
  std::getline(local_csv, h1);
  std::getline(collected_csv, h2);
  EXPECT_EQ(h1, h2);
}

}  // namespace
}  // namespace iif
