// The `iif` program end to end: exit codes, run/validate/nodes/sweep/cache, the report, --out,
// a warm second run. Graphs use the test plugin's nodes (plugin.const, plugin.add_one, plugin.fail).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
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
  // `env` goes before the program: "PATH=... " to put stand-ins for sbatch / squeue first.
  // `stderr_too` false: stdout only (for JSON that warnings on stderr would break).
  Result iif(const std::string& args, const std::string& env = "", bool stderr_too = true) {
    std::string cmd = env + std::string(IIF_CLI) + " " + args + " --plugin " + IIF_PLUGIN_GOOD +
                      (stderr_too ? " 2>&1" : " 2>/dev/null");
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

// `validate --expand` prints what a graph's includes expand to; `--keys` the cache keys, which a
// graph and its hand-written expansion share.
TEST_F(CliTest, ValidateExpandsIncludesAndPrintsKeys) {
  write("part.json", R"({"inputs": {"x": {}}, "nodes": [{"id": "b", "type": "plugin.add_one", "inputs": {"x": "x"}}],
                        "outputs": {"out": "b.out"}})");
  write("inc.json", R"({"vars": {"start": 1},
    "nodes": [{"id": "a", "type": "plugin.const", "params": {"value": "${start}"}},
              {"id": "p", "graph": "part.json", "prefix": "", "inputs": {"x": "a.out"}}],
    "outputs": {"b": "p.out"}})");
  Result e = iif("validate --expand " + path("inc.json"));
  ASSERT_EQ(e.code, 0) << e.output;
  json expanded = json::parse(e.output);
  EXPECT_EQ(expanded["nodes"][1], json::parse(R"({"id": "b", "type": "plugin.add_one", "inputs": {"x": "a.out"}})"));
  EXPECT_EQ(expanded["outputs"]["b"], "b.out");
  Result k1 = iif("validate --keys " + path("inc.json")), k2 = iif("validate --keys " + path("good.json"));
  ASSERT_EQ(k1.code, 0) << k1.output;
  EXPECT_NE(k1.output.find("\nb plugin.add_one "), std::string::npos) << k1.output;
  EXPECT_EQ(k1.output.substr(k1.output.find('\n')), k2.output.substr(k2.output.find('\n')));  // same keys
  write("part.json", R"({"nodes": [], "vars": {}, "inputs": {}})");
  Result bad = iif("validate --expand " + path("inc.json"));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("nodes[1].inputs.x: part.json has no input 'x'"), std::string::npos) << bad.output;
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

// A stale library in IIF_PLUGIN_PATH (here: a file that is not a library, and one built for
// another ABI) stops only what needs it: other graphs run and validate with one warning per
// file; a graph of a type it may have provided fails naming the type, the file and why (exit 2);
// `iif nodes` lists the failures and exits 2 (docs/cli.md).
TEST_F(CliTest, AStalePluginStopsOnlyWhatNeedsIt) {
  fs::create_directories(dir_ / "plugins");
  write("plugins/stale.so", "not a shared library\n");
  const std::string stale = fs::canonical(dir_ / "plugins/stale.so").string();
  const std::string bad_abi = fs::canonical(IIF_PLUGIN_BAD_ABI).string();
  const std::string env = "IIF_PLUGIN_PATH=" + path("plugins") + ":" + bad_abi + " ";
  auto count = [](const std::string& text, const std::string& what) {
    size_t n = 0;
    for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
  };

  Result run = iif("run " + path("good.json") + " --no-cache --out " + path("out"), env);
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_EQ(iif::read_json_file(dir_ / "out/b.json"), json(2.0));
  EXPECT_EQ(count(run.output, "warning: plugin " + stale + ": cannot load: "), 1u) << run.output;
  EXPECT_EQ(count(run.output, "warning: plugin " + bad_abi + ": built for iif ABI version 99"), 1u) << run.output;
  EXPECT_EQ(iif("validate " + path("good.json"), env).code, 0);

  write("scale.json", R"({"nodes": [{"id": "s", "type": "example.scale"}], "outputs": {"s": "s.out"}})");
  for (const char* cmd : {"run --no-cache", "validate"}) {
    Result r = iif(std::string(cmd) + " " + path("scale.json"), env);
    EXPECT_EQ(r.code, 2) << cmd << r.output;
    EXPECT_NE(r.output.find("nodes[0].type: unknown node type 'example.scale'; it may come from one of the plugins that failed "
                            "to load: plugin " + stale + ": cannot load: "),
              std::string::npos) << r.output;
    EXPECT_NE(r.output.find("; plugin " + bad_abi + ": built for iif ABI version 99"), std::string::npos) << r.output;
  }

  Result list = iif("nodes", env);
  EXPECT_EQ(list.code, 2) << list.output;
  EXPECT_NE(list.output.find("plugin.const"), std::string::npos) << list.output;  // the rest is listed
  EXPECT_NE(list.output.find("plugins that failed to load"), std::string::npos) << list.output;
  EXPECT_NE(list.output.find("  " + stale + "\n    cannot load: "), std::string::npos) << list.output;
  Result js = iif("nodes --json", env, false);
  EXPECT_EQ(js.code, 2);
  json j = json::parse(js.output);
  ASSERT_EQ(j["failed_plugins"].size(), 2u) << js.output;
  EXPECT_EQ(j["failed_plugins"][0]["path"], stale);
  EXPECT_EQ(iif("nodes plugin.const", env).code, 0);  // a node that is there is described
  Result unknown = iif("nodes example.scale", env);
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.output.find("unknown node type 'example.scale'; it may come from"), std::string::npos) << unknown.output;
  EXPECT_EQ(iif("nodes", "IIF_PLUGIN_PATH= ").code, 0);  // no failures: exit 0
}

// core.number, the built-in constant, feeds a Number input; its value is a parameter like any.
TEST_F(CliTest, CoreNumberFeedsANumberInput) {
  write("number.json", R"({"nodes": [{"id": "k", "type": "core.number", "params": {"value": 4}},
                                     {"id": "b", "type": "plugin.add_one", "inputs": {"x": "k.out"}}],
                          "outputs": {"b": "b.out", "k": "k.out"}})");
  Result r = iif("run " + path("number.json") + " --no-cache --out " + path("out") + " --set k.value=-2.5");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(iif::read_json_file(dir_ / "out/b.json"), json(-1.5));
  EXPECT_EQ(iif::read_json_file(dir_ / "out/k.json"), json(-2.5));
  Result d = iif("nodes core.number --json", "", false);
  ASSERT_EQ(d.code, 0) << d.output;
  json j = json::parse(d.output);
  EXPECT_EQ(j["outputs"][0]["type"], "Number");
  EXPECT_EQ(j["params"][0]["name"], "value");
  EXPECT_EQ(j["source"], "built-in");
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

// --slurm and --collect without a cluster: a stand-in sbatch keeps the script and prints a job
// id, a stand-in squeue lists the tasks named in a file, and the test plays the cluster by running
// the script once per array index (tests/cluster/ does it on a real one).
TEST_F(CliTest, SlurmSubmitCollectAndResubmitWithAStandInSbatch) {
  fs::create_directories(dir_ / "bin");
  write("bin/sbatch", "#!/bin/sh\nn=$(cat " + path("next_id") + " 2>/dev/null || echo 100)\n" +
                          "cp \"$2\" " + path("submitted_") + "$n.sbatch\necho $((n + 1)) > " + path("next_id") +
                          "\necho \"$n\"\n");
  write("bin/squeue", "#!/bin/sh\ncat " + path("queued") + " 2>/dev/null\nexit 0\n");
  fs::permissions(dir_ / "bin/sbatch", fs::perms::owner_all);
  fs::permissions(dir_ / "bin/squeue", fs::perms::owner_all);
  const std::string env = "PATH=" + path("bin") + ":$PATH ";
  const std::string common = path("sweep.json") + " --out " + path("sl") + " --cache " + path("cache");

  Result r = iif("sweep " + common + " --slurm --max-parallel 2 --time 5:00 --sbatch-arg=--qos=low", env);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("submitted job 100: 3 variant(s) as array 0-2%2"), std::string::npos) << r.output;
  std::ifstream in(dir_ / "sl/slurm/array.sbatch");
  const std::string script((std::istreambuf_iterator<char>(in)), {});
  for (const std::string& part : {std::string("#SBATCH --array=0-2%2\n"), std::string("#SBATCH --time=5:00\n"),
                                  std::string("#SBATCH --qos=low\n"), "#SBATCH --output=" + path("sl/logs") + "/%a-%A.out",
                                  " sweep " + path("sweep.json") + " --variant \"$SLURM_ARRAY_TASK_ID\" --out " +
                                      path("sl/tasks") + "/\"$SLURM_ARRAY_TASK_ID\" --cache " + path("cache"),
                                  std::string(" --plugin ") + IIF_PLUGIN_GOOD})
    EXPECT_NE(script.find(part), std::string::npos) << part << " in\n" << script;
  EXPECT_TRUE(fs::exists(dir_ / "submitted_100.sbatch"));

  // The cluster runs tasks 0 and 1; task 2 never starts.
  auto run_task = [&](int k) {
    return std::system(("cd " + path("sl") + " && SLURM_ARRAY_TASK_ID=" + std::to_string(k) + " bash " +
                        path("sl/slurm/array.sbatch") + " > " + path("sl/logs/") + std::to_string(k) + "-100.out 2>&1")
                           .c_str());
  };
  ASSERT_EQ(run_task(0), 0);
  ASSERT_EQ(run_task(1), 0);
  r = iif("sweep " + path("sweep.json") + " --collect --out " + path("sl"), env);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("collected 3 variant(s): 2 ok, 0 failed, 0 cancelled, 1 missing"), std::string::npos) << r.output;
  json res = iif::read_json_file(dir_ / "sl/results.json");
  EXPECT_EQ(res["variants"][0]["metrics"]["b.value"], 2.0);
  EXPECT_EQ(res["variants"][1]["metrics"]["b.value"], 3.0);
  EXPECT_EQ(res["variants"][2]["status"], "missing");
  EXPECT_EQ(res["variants"][2]["error"], "no task log: the task never started");

  // Task 2 is still queued: not submitted again.
  write("queued", "2\n");
  r = iif("sweep " + common + " --slurm", env);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("still pending or running from an earlier submission, not submitted again: 2"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "submitted_101.sbatch"));
  EXPECT_NE(iif("sweep " + path("sweep.json") + " --collect --out " + path("sl"), env).output.find("still pending or running"),
            std::string::npos);
  // It died: a re-submission runs only it.
  fs::remove(dir_ / "queued");
  r = iif("sweep " + common + " --slurm", env);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("submitted job 101: 1 variant(s) as array 2 (2 already have a result)"), std::string::npos)
      << r.output;
  ASSERT_EQ(run_task(2), 0);
  r = iif("sweep " + path("sweep.json") + " --collect --out " + path("sl"), env);
  EXPECT_EQ(r.code, 0) << r.output;
  // The collected table is the local sweep's.
  ASSERT_EQ(iif("sweep " + path("sweep.json") + " --out " + path("local") + " --no-cache").code, 0);
  json local = iif::read_json_file(dir_ / "local/results.json"), collected = iif::read_json_file(dir_ / "sl/results.json");
  ASSERT_EQ(local["variants"].size(), collected["variants"].size());
  for (size_t k = 0; k < local["variants"].size(); ++k) {
    EXPECT_EQ(local["variants"][k]["name"], collected["variants"][k]["name"]);
    EXPECT_EQ(local["variants"][k]["metrics"], collected["variants"][k]["metrics"]);
    EXPECT_EQ(collected["variants"][k]["status"], "ok");
  }
  r = iif("sweep " + common + " --slurm", env);
  EXPECT_NE(r.output.find("nothing submitted"), std::string::npos) << r.output;

  // Usage errors: Slurm options without --slurm, --collect with --slurm.
  EXPECT_EQ(iif("sweep " + common + " --time 5:00").code, 2);
  EXPECT_EQ(iif("sweep " + common + " --wait").code, 2);
  EXPECT_EQ(iif("sweep " + common + " --slurm --collect", env).code, 2);
  // sbatch's refusal is reported, with exit 1.
  write("bin/sbatch", "#!/bin/sh\necho 'sbatch: error: invalid partition specified: nope' >&2\nexit 1\n");
  fs::remove_all(dir_ / "sl/tasks/2");
  r = iif("sweep " + common + " --slurm --partition nope", env);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("sbatch failed: sbatch: error: invalid partition specified: nope"), std::string::npos) << r.output;
}

TEST_F(CliTest, BatchRunsAGraphOverSceneFolders) {
  write("scened.json", R"({"vars": {"start": 1, "scene": null},
      "nodes": [{"id": "a", "type": "plugin.const", "params": {"value": "${start}"}},
                {"id": "b", "type": "plugin.add_one", "inputs": {"x": "a.out"}}],
      "outputs": {"b": "b.out"}})");
  for (const char* d : {"rooms/studio", "rooms/office", "other/office"}) fs::create_directories(dir_ / d);
  write("rooms/list.txt", "# the family\nstudio\n\n" + path("other/office") + "\n");
  Result r = iif("batch " + path("scened.json") + " " + path("rooms/office") + " --scenes " + path("rooms/list.txt") +
                 " --out " + path("b") + " --no-cache --set start=4");
  ASSERT_EQ(r.code, 0) << r.output;
  json doc = iif::read_json_file(dir_ / "b/scened.batch.json");
  EXPECT_EQ(doc["base"], path("scened.json"));
  ASSERT_EQ(doc["variants"].size(), 3u);
  // Two folders named "office": those rows are named by their paths.
  EXPECT_EQ(doc["variants"][0]["name"], path("rooms/office"));
  EXPECT_EQ(doc["variants"][1]["name"], "studio");
  EXPECT_EQ(doc["variants"][2]["name"], path("other/office"));
  EXPECT_EQ(doc["variants"][1]["set"]["scene"], path("rooms/studio"));
  json res = iif::read_json_file(dir_ / "b/results.json");
  ASSERT_EQ(res["variants"].size(), 3u);
  EXPECT_EQ(res["variants"][1]["name"], "studio");
  EXPECT_EQ(res["variants"][1]["overrides"]["scene"], path("rooms/studio"));
  EXPECT_EQ(res["variants"][1]["metrics"]["b.value"], 5.0);  // --set applies to every scene
  std::ifstream md(dir_ / "b/results.md");
  EXPECT_NE(std::string((std::istreambuf_iterator<char>(md)), {}).find("| studio | " + path("rooms/studio") + " | ok |"),
            std::string::npos);
  // A local batch's folder is not a Slurm one: collecting there would replace its table.
  r = iif("batch --collect --out " + path("b"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("nothing was submitted there with --slurm"), std::string::npos) << r.output;
  EXPECT_EQ(iif::read_json_file(dir_ / "b/results.json")["variants"][1]["status"], "ok");
  r = iif("batch " + path("scened.json") + " " + path("rooms/office") + " --scenes " + path("rooms/list.txt") + " --out " +
          path("b") + " --list");
  EXPECT_NE(r.output.find("1\tstudio"), std::string::npos) << r.output;

  // Refusals: another scene list into the same folder, --set scene, a missing folder, a sweep file.
  r = iif("batch " + path("scened.json") + " " + path("rooms/studio") + " --out " + path("b") + " --no-cache");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("is a batch of other scenes or another graph"), std::string::npos) << r.output;
  r = iif("batch " + path("scened.json") + " " + path("rooms/studio") + " --out " + path("b2") + " --set scene=/x");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("the scenes are the batch's rows"), std::string::npos) << r.output;
  r = iif("batch " + path("scened.json") + " " + path("rooms/nowhere") + " --out " + path("b3"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("scene '" + path("rooms/nowhere") + "' is not a folder"), std::string::npos) << r.output;
  write("rooms/bad.txt", "studio\nnowhere\n");
  r = iif("batch " + path("scened.json") + " --scenes " + path("rooms/bad.txt") + " --out " + path("b4"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find(path("rooms/bad.txt") + ":2: '" + path("rooms/nowhere") + "' is not a folder"), std::string::npos)
      << r.output;
  r = iif("batch " + path("sweep.json") + " " + path("rooms/studio") + " --out " + path("b5"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("is a sweep file"), std::string::npos) << r.output;
  EXPECT_EQ(iif("batch " + path("scened.json") + " --out " + path("b6")).code, 2);  // no scenes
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
