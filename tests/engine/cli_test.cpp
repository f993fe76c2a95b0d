// The `iif` program end to end: exit codes, run/validate/nodes/sweep/cache, the report, --out,
// a warm second run. Graphs use the test plugin's nodes (plugin.const, plugin.add_one, plugin.fail).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "iif/graph.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Result {
  int code;
  std::string output;  // stdout + stderr
};

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("iif_cli_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    write("good.json", R"({"vars": {"start": 1},
      "nodes": [{"id": "a", "type": "plugin.const", "params": {"value": "${start}"}},
                {"id": "b", "type": "plugin.add_one", "inputs": {"x": "a.out"}}],
      "outputs": {"b": "b.out"}})");
    write("fail.json", R"({"nodes": [{"id": "a", "type": "plugin.const"},
                                     {"id": "f", "type": "plugin.fail", "inputs": {"x": "a.out"}}],
                          "outputs": {"f": "f.out"}})");
    write("bad.json", R"({"nodes": [{"id": "a", "type": "plugin.nope"},
                                    {"id": "b", "type": "plugin.add_one", "params": {"zz": 1}}],
                         "outputs": {"b": "b.out"}})");
    write("sweep.json", R"({"base": "good.json", "grid": {"start": [1, 2, 3]}})");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir_ / name) << text; }
  Result iif(const std::string& args) {
    std::string cmd = std::string(IIF_CLI) + " " + args + " --plugin " + IIF_PLUGIN_GOOD + " 2>&1";
    if (args.rfind("cache", 0) == 0 || args.find("--help") != std::string::npos)
      cmd = std::string(IIF_CLI) + " " + args + " 2>&1";
    Result r{0, {}};
    FILE* p = ::popen(cmd.c_str(), "r");
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
    int status = ::pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
  }
  std::string path(const std::string& name) { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(CliTest, RunTwiceSecondRunIsCached) {
  std::string common = path("good.json") + " --cache " + path("cache") + " --out " + path("out");
  Result first = iif("run " + common + " --report " + path("r1.json"));
  ASSERT_EQ(first.code, 0) << first.output;
  EXPECT_NE(first.output.find("2 ran, 0 cached"), std::string::npos) << first.output;
  EXPECT_EQ(iif::read_json_file(dir_ / "out/b.json"), json(2.0));
  Result second = iif("run " + common + " --report " + path("r2.json"));
  ASSERT_EQ(second.code, 0) << second.output;
  json r2 = iif::read_json_file(dir_ / "r2.json");
  EXPECT_EQ(r2["status"], "ok");
  for (const auto& n : r2["nodes"]) EXPECT_EQ(n["status"], "cached");
  EXPECT_EQ(r2["metrics"]["b.value"], 2.0);
  for (const char* k : {"id", "type", "status", "seconds", "peak_rss_bytes", "key"}) EXPECT_TRUE(r2["nodes"][0].contains(k)) << k;
  // --set changes the result and re-runs only what depends on it.
  Result third = iif("run " + common + " --set start=5 --report " + path("r3.json"));
  ASSERT_EQ(third.code, 0) << third.output;
  EXPECT_EQ(iif::read_json_file(dir_ / "out/b.json"), json(6.0));
}

TEST_F(CliTest, ExitCodes) {
  Result fail = iif("run " + path("fail.json") + " --no-cache");
  EXPECT_EQ(fail.code, 1) << fail.output;
  EXPECT_NE(fail.output.find("error: node 'f' (plugin.fail): file missing.exr does not exist"), std::string::npos)
      << fail.output;
  Result bad = iif("run " + path("bad.json") + " --no-cache");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("nodes[0].type: unknown node type 'plugin.nope'"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("nodes[1].params.zz: unknown parameter"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("nodes[1].inputs.x: missing required input"), std::string::npos) << bad.output;
  EXPECT_EQ(iif("validate " + path("good.json") + " " + path("sweep.json")).code, 0);
  EXPECT_EQ(iif("run " + path("good.json") + " --no-cache --bogus").code, 2);
  EXPECT_EQ(iif("run " + path("good.json") + " --no-cache --output nope").code, 2);
  Result help = iif("run --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.output.find("usage: iif run GRAPH"), std::string::npos);
}

TEST_F(CliTest, AFailingNodeCancelsOnlyItsDependants) {
  // b is an independent branch; g needs the failing f.
  write("branches.json", R"({"nodes": [{"id": "a", "type": "plugin.const", "params": {"value": 1}},
      {"id": "b", "type": "plugin.add_one", "inputs": {"x": "a.out"}},
      {"id": "f", "type": "plugin.fail", "inputs": {"x": "a.out"}},
      {"id": "g", "type": "plugin.add_one", "inputs": {"x": "f.out"}}],
    "outputs": {"b": "b.out", "g": "g.out"}})");
  std::string common = path("branches.json") + " --cache " + path("cache") + " --out " + path("out");
  Result first = iif("run " + common + " --report " + path("r1.json"));
  EXPECT_EQ(first.code, 1) << first.output;
  for (const char* line : {"error: node 'f' (plugin.fail): file missing.exr does not exist",
                           "cancelled: node 'g' (plugin.add_one): needs the output of failed node 'f'",
                           "not produced: output 'g' (node 'g' was cancelled: needs the output of failed node 'f')",
                           "2 ran, 0 cached, 0 skipped, 1 failed, 1 cancelled"})
    EXPECT_NE(first.output.find(line), std::string::npos) << line << "\n" << first.output;
  EXPECT_EQ(iif::read_json_file(dir_ / "out/b.json"), json(2.0));  // the produced output is written
  EXPECT_FALSE(fs::exists(dir_ / "out/g.json"));
  json r1 = iif::read_json_file(dir_ / "r1.json");
  EXPECT_EQ(r1["status"], "failed");
  EXPECT_EQ(r1["failures"][0]["node"], "f");
  EXPECT_EQ(r1["failures"][0]["message"], "file missing.exr does not exist");
  EXPECT_EQ(r1["cancelled"][0]["node"], "g");
  EXPECT_EQ(r1["missing_outputs"]["g"], "node 'g' was cancelled: needs the output of failed node 'f'");
  // A re-run computes only what is missing: f (failing again); a and b come from the cache.
  Result second = iif("run " + common + " --report " + path("r2.json"));
  EXPECT_EQ(second.code, 1) << second.output;
  json r2 = iif::read_json_file(dir_ / "r2.json");
  std::map<std::string, std::string> st;
  for (const auto& n : r2["nodes"]) st[n["id"]] = n["status"];
  EXPECT_EQ(st["a"], "cached");
  EXPECT_EQ(st["b"], "cached");
  EXPECT_EQ(st["f"], "failed");
  EXPECT_EQ(st["g"], "cancelled");
  // --fail-fast: same exit code and error; nothing the failure did not reach is required to run.
  Result fast = iif("run " + path("branches.json") + " --no-cache --fail-fast");
  EXPECT_EQ(fast.code, 1) << fast.output;
  EXPECT_NE(fast.output.find("error: node 'f' (plugin.fail): file missing.exr does not exist"), std::string::npos)
      << fast.output;
  // A sweep goes on after a failing variant and tabulates the failure.
  write("fsweep.json", R"({"base": "branches.json", "grid": {"a.value": [1, 2]}})");
  Result sw = iif("sweep " + path("fsweep.json") + " --out " + path("fsw") + " --cache " + path("cache"));
  EXPECT_EQ(sw.code, 1) << sw.output;
  json res = iif::read_json_file(dir_ / "fsw/results.json");
  ASSERT_EQ(res["variants"].size(), 2u);
  EXPECT_EQ(res["variants"][1]["status"], "failed");
  EXPECT_EQ(res["variants"][1]["failed"], 1);
  EXPECT_EQ(res["variants"][1]["cancelled"], 1);
  EXPECT_EQ(res["variants"][1]["metrics"]["b.value"], 3.0);  // the independent branch still ran
}

TEST_F(CliTest, NodesListsAndDescribes) {
  Result one = iif("nodes plugin.const --json");
  ASSERT_EQ(one.code, 0) << one.output;
  json j = json::parse(one.output);
  EXPECT_EQ(j["params"][0]["name"], "value");
  EXPECT_EQ(j["source"], fs::canonical(IIF_PLUGIN_GOOD).string());
  Result md = iif("nodes --markdown");
  EXPECT_NE(md.output.find("### `plugin.const` (version 1)"), std::string::npos);
}

TEST_F(CliTest, SweepWritesTables) {
  Result r = iif("sweep " + path("sweep.json") + " --out " + path("sw") + " --cache " + path("cache"));
  ASSERT_EQ(r.code, 0) << r.output;
  json res = iif::read_json_file(dir_ / "sw/results.json");
  ASSERT_EQ(res["variants"].size(), 3u);
  EXPECT_EQ(res["variants"][2]["metrics"]["b.value"], 4.0);
  EXPECT_TRUE(fs::exists(dir_ / "sw/results.md"));
  EXPECT_TRUE(fs::exists(dir_ / "sw/results.csv"));
  Result list = iif("sweep " + path("sweep.json") + " --list");
  EXPECT_NE(list.output.find("2\tstart=3"), std::string::npos) << list.output;
}

TEST_F(CliTest, SetFilesForRunValidateAndSweep) {
  write("start5.json", R"({"doc": "start at 5", "start": 5})");
  write("start7.json", R"({"start": 7})");
  // run: set files in order, then --set (later wins).
  Result r = iif("run " + path("good.json") + " --no-cache --out " + path("o1") + " --set-file " + path("start5.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(iif::read_json_file(dir_ / "o1/b.json"), json(6.0));
  r = iif("run " + path("good.json") + " --no-cache --out " + path("o2") + " --set-file " + path("start5.json") +
          " --set-file " + path("start7.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(iif::read_json_file(dir_ / "o2/b.json"), json(8.0));
  r = iif("run " + path("good.json") + " --no-cache --out " + path("o3") + " --set start=2 --set-file " + path("start7.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(iif::read_json_file(dir_ / "o3/b.json"), json(3.0));  // --set after every set file
  // A pattern key (node part with '*').
  r = iif("run " + path("good.json") + " --no-cache --out " + path("o4") + " --set '*a.value=10'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(iif::read_json_file(dir_ / "o4/b.json"), json(11.0));
  // Errors name the set file (and the key); exit code 2.
  r = iif("run " + path("good.json") + " --no-cache --set-file " + path("missing.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("set file " + path("missing.json") + ": cannot open file"), std::string::npos) << r.output;
  write("typo.json", R"({"a.valu": 1})");
  r = iif("validate " + path("good.json") + " --set-file " + path("typo.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("set file " + path("typo.json") + ": a.valu: unknown parameter of plugin.const"), std::string::npos)
      << r.output;
  // sweep: a set file in the sweep file, relative to it, and one on the command line.
  fs::create_directories(dir_ / "sweeps");
  write("sweeps/s.json", R"({"base": "../good.json", "set_files": ["../start5.json"],
                             "variants": [{"name": "five"}, {"name": "nine", "set": {"a.value": 9}}]})");
  r = iif("sweep " + path("sweeps/s.json") + " --out " + path("sw1") + " --no-cache");
  ASSERT_EQ(r.code, 0) << r.output;
  json res = iif::read_json_file(dir_ / "sw1/results.json");
  EXPECT_EQ(res["variants"][0]["metrics"]["b.value"], 6.0);
  EXPECT_EQ(res["variants"][1]["metrics"]["b.value"], 10.0);
  r = iif("sweep " + path("sweeps/s.json") + " --out " + path("sw2") + " --no-cache --set-file " + path("start7.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  res = iif::read_json_file(dir_ / "sw2/results.json");
  EXPECT_EQ(res["variants"][0]["metrics"]["b.value"], 8.0);
  EXPECT_EQ(iif("validate " + path("sweeps/s.json")).code, 0);
}

TEST_F(CliTest, CacheStatsAndGc) {
  ASSERT_EQ(iif("run " + path("good.json") + " --cache " + path("cache")).code, 0);
  Result stats = iif("cache stats --cache " + path("cache"));
  EXPECT_EQ(stats.code, 0);
  EXPECT_NE(stats.output.find("entries:   4"), std::string::npos) << stats.output;  // 2 nodes x (value + meta)
  Result gc = iif("cache gc --max-size 0 --cache " + path("cache"));
  EXPECT_EQ(gc.code, 0) << gc.output;
  EXPECT_NE(iif("cache stats --cache " + path("cache")).output.find("entries:   0"), std::string::npos);
  EXPECT_EQ(iif("cache gc --max-size lots --cache " + path("cache")).code, 2);
}

}  // namespace
