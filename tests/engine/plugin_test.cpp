// Plugin loading: a good plugin's node runs and caches; ABI mismatch, duplicate ids, and the
// same file twice.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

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

}  // namespace
}  // namespace iif
