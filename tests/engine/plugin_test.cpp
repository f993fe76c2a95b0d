// Plugin loading: a good plugin's node runs and caches; ABI, SDK, nlohmann-json and C++ library
// mismatches, duplicate ids, the same file twice, and load_plugins() going on past bad files.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "iif/executor.h"
#include "iif/plugin.h"
#include "iif/values.h"
#include "test_nodes.h"

namespace iif {
namespace {

namespace fs = std::filesystem;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Plugin, LoadsAndRuns) {
  Registry r = testing::test_registry();
  r.load_plugin(IIF_PLUGIN_GOOD);
  ASSERT_TRUE(r.find_node("plugin.add_one"));
  EXPECT_EQ(r.node_source("plugin.add_one"), fs::canonical(IIF_PLUGIN_GOOD).string());
  Graph g = build_graph(nlohmann::json::parse(R"({"nodes": [
      {"id": "a", "type": "test.const", "params": {"value": 2}},
      {"id": "p", "type": "plugin.add_one", "inputs": {"x": "a.out"}}], "outputs": {"p": "p.out"}})"),
                        r);
  Cache cache;
  RunOptions opt;
  opt.cache = &cache;
  RunResult first = run_graph(g, r, opt);
  ASSERT_TRUE(first.ok()) << first.error;
  EXPECT_EQ(std::dynamic_pointer_cast<const Number>(first.outputs.at("p"))->value, 3.0);
  RunResult second = run_graph(g, r, opt);
  EXPECT_EQ(second.count(NodeStatus::Ran), 0u);
}

TEST(Plugin, SameFileTwiceIsANoOp) {
  Registry r;
  r.load_plugin(IIF_PLUGIN_GOOD);
  EXPECT_NO_THROW(r.load_plugin(IIF_PLUGIN_GOOD));
  // Another spelling of the same path is the same file.
  fs::path other = fs::path(IIF_PLUGIN_GOOD).parent_path() / "." / fs::path(IIF_PLUGIN_GOOD).filename();
  EXPECT_NO_THROW(r.load_plugin(other));
  EXPECT_EQ(r.nodes().size(), 3u);
}

TEST(Plugin, AbiMismatchIsRefusedNamingFileAndVersions) {
  Registry r;
  std::string m = message_of([&] { r.load_plugin(IIF_PLUGIN_BAD_ABI); });
  EXPECT_NE(m.find(fs::canonical(IIF_PLUGIN_BAD_ABI).string()), std::string::npos) << m;
  EXPECT_NE(m.find("ABI version 99"), std::string::npos) << m;
  EXPECT_NE(m.find("ABI version " + std::to_string(IIF_ABI_VERSION)), std::string::npos) << m;
  EXPECT_TRUE(r.nodes().empty());
}

TEST(Plugin, DuplicateIdAcrossLibrariesNamesBoth) {
  Registry r;
  r.load_plugin(IIF_PLUGIN_GOOD);
  std::string m = message_of([&] { r.load_plugin(IIF_PLUGIN_DUP); });
  EXPECT_NE(m.find("plugin.add_one"), std::string::npos) << m;
  EXPECT_NE(m.find(fs::canonical(IIF_PLUGIN_GOOD).string()), std::string::npos) << m;
  EXPECT_NE(m.find(fs::canonical(IIF_PLUGIN_DUP).string()), std::string::npos) << m;
  EXPECT_EQ(r.node_source("plugin.add_one"), fs::canonical(IIF_PLUGIN_GOOD).string());  // unchanged
}

TEST(Plugin, PluginCannotShadowABuiltin) {
  Registry r;
  r.add_node({NodeSchema("plugin.add_one", 1, "built in").output("out", "Number"), [](NodeContext&) {}});
  std::string m = message_of([&] { r.load_plugin(IIF_PLUGIN_GOOD); });
  EXPECT_NE(m.find("by built-in and by " + fs::canonical(IIF_PLUGIN_GOOD).string()), std::string::npos) << m;
}

TEST(Plugin, MissingFileAndEnvironmentPath) {
  Registry r;
  EXPECT_NE(message_of([&] { r.load_plugin("/nonexistent/libx.so"); }).find("/nonexistent/libx.so"), std::string::npos);
  ::setenv("IIF_PLUGIN_PATH", fs::path(IIF_PLUGIN_GOOD).string().c_str(), 1);
  Registry e;
  e.load_plugins({});
  EXPECT_TRUE(e.find_node("plugin.add_one"));
  ::unsetenv("IIF_PLUGIN_PATH");
}

// build_mismatch names the part that differs and both sides' values; compatible builds give "".
TEST(PluginBuildInfo, MismatchNamesBothVersions) {
  const iif_build_info host = this_build_info();
  EXPECT_EQ(build_mismatch(host, host), "");
  iif_build_info p = host;
  p.sdk_patch += 3;  // a patch release is compatible
  EXPECT_EQ(build_mismatch(p, host), "");
  p = host;
  p.compiler[0] = 'X';  // so is another compiler on the same standard library
  p.gxx_abi_version += 1;
  EXPECT_EQ(build_mismatch(p, host), "");

  auto v = [](uint32_t a, uint32_t b, uint32_t c) {
    return std::to_string(a) + "." + std::to_string(b) + "." + std::to_string(c);
  };
  p = host;
  p.abi = 7;
  std::string m = build_mismatch(p, host);
  EXPECT_NE(m.find("ABI version 7, this host has ABI version " + std::to_string(host.abi)), std::string::npos) << m;
  p = host;
  p.sdk_minor += 1;
  m = build_mismatch(p, host);
  EXPECT_NE(m.find("iif SDK " + v(p.sdk_major, p.sdk_minor, p.sdk_patch) + ", this host is iif " +
                   v(host.sdk_major, host.sdk_minor, host.sdk_patch)), std::string::npos) << m;
  p = host;
  p.json_patch += 1;
  m = build_mismatch(p, host);
  EXPECT_NE(m.find("nlohmann-json " + v(p.json_major, p.json_minor, p.json_patch) + ", this host with nlohmann-json " +
                   v(host.json_major, host.json_minor, host.json_patch)), std::string::npos) << m;
  p = host;
  p.json_diagnostics = !host.json_diagnostics;
  EXPECT_NE(build_mismatch(p, host).find("JSON_DIAGNOSTICS=" + std::to_string(p.json_diagnostics)), std::string::npos);
  p = host;
  p.cxx_stdlib = host.cxx_stdlib == IIF_STDLIB_LIBCXX ? IIF_STDLIB_LIBSTDCXX : IIF_STDLIB_LIBCXX;
  m = build_mismatch(p, host);
  EXPECT_NE(m.find("libc++"), std::string::npos) << m;
  EXPECT_NE(m.find("libstdc++"), std::string::npos) << m;
  if (host.cxx_stdlib == IIF_STDLIB_LIBSTDCXX) {
    p = host;
    p.cxx11_string_abi = !host.cxx11_string_abi;
    m = build_mismatch(p, host);
    EXPECT_NE(m.find("_GLIBCXX_USE_CXX11_ABI=" + std::to_string(p.cxx11_string_abi) + ", this host with _GLIBCXX_USE_CXX11_ABI=" +
                     std::to_string(host.cxx11_string_abi)), std::string::npos) << m;
  }
}

// A plugin whose build information differs is refused before its entry point runs.
TEST(Plugin, BuildMismatchIsRefusedBeforeItsCodeRuns) {
  const iif_build_info host = this_build_info();
  for (const char* lib : {IIF_PLUGIN_BAD_JSON, IIF_PLUGIN_BAD_SDK, IIF_PLUGIN_BAD_STDLIB}) {
    Registry r;
    std::string m = message_of([&] { r.load_plugin(lib); });
    EXPECT_EQ(m.rfind("plugin " + fs::canonical(lib).string() + ": built ", 0), 0u) << m;
    EXPECT_FALSE(r.find_node("plugin.never")) << lib;
  }
  Registry r;
  std::string json = message_of([&] { r.load_plugin(IIF_PLUGIN_BAD_JSON); });
  EXPECT_NE(json.find("this host with nlohmann-json " + std::to_string(host.json_major) + "." +
                      std::to_string(host.json_minor) + "." + std::to_string(host.json_patch)),
            std::string::npos) << json;
  EXPECT_NE(message_of([&] { r.load_plugin(IIF_PLUGIN_BAD_SDK); }).find("iif SDK"), std::string::npos);
}

// load_plugins goes on past a file that is not a library, a missing file and a wrong ABI,
// records each once, and loads the good plugin; the unknown-type message names the failures.
TEST(Plugin, LoadPluginsRecordsFailuresAndGoesOn) {
  fs::path dir = fs::temp_directory_path() / ("iif_plugin_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "stale.so") << "not a shared library\n";
  Registry r;
  r.load_plugins({dir, IIF_PLUGIN_BAD_ABI, "/nonexistent/gone.so", IIF_PLUGIN_GOOD, dir}, false);
  EXPECT_TRUE(r.find_node("plugin.add_one"));
  const auto& failed = r.failed_plugins();
  ASSERT_EQ(failed.size(), 3u);  // the folder named twice reports stale.so once
  EXPECT_EQ(failed[0].path, fs::canonical(dir / "stale.so").string());
  EXPECT_EQ(failed[0].reason.rfind("cannot load: ", 0), 0u) << failed[0].reason;
  EXPECT_NE(failed[1].reason.find("ABI version 99"), std::string::npos) << failed[1].reason;
  EXPECT_EQ(failed[2].path, "/nonexistent/gone.so");
  EXPECT_EQ(failed[2].reason.rfind("cannot open: ", 0), 0u) << failed[2].reason;

  std::string m = r.unknown_node_message("example.scale");
  EXPECT_EQ(m.rfind("unknown node type 'example.scale'; it may come from one of the plugins that failed to load: ", 0), 0u) << m;
  for (const auto& f : failed) EXPECT_NE(m.find(f.message()), std::string::npos) << m;
  // ... and graph validation uses it.
  try {
    build_graph(nlohmann::json::parse(R"({"nodes": [{"id": "s", "type": "example.scale"}], "outputs": {"s": "s.out"}})"), r);
    ADD_FAILURE() << "expected a validation error";
  } catch (const GraphValidationError& e) {
    ASSERT_EQ(e.errors().size(), 1u);
    EXPECT_EQ(e.errors()[0].str(), "nodes[0].type: " + m);
  }
  EXPECT_EQ(Registry().unknown_node_message("x.y"), "unknown node type 'x.y' (see `iif nodes`)");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace iif
