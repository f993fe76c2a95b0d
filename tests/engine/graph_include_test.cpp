// Graphs that include graphs: an expanded include is exactly the hand-written graph (same ids,
// params, wires, seeds: same cache keys, also under --set), nested includes, and the errors
// (missing file, cycle, unknown variable / input / output) naming the file and the JSON path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "iif/executor.h"
#include "iif/graph.h"
#include "iif/sweep.h"
#include "test_nodes.h"

namespace iif {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const Registry& reg() {
  static Registry r = testing::test_registry();
  return r;
}

// An included graph: two required-and-optional inputs, variables (one spliced into a string
// parameter as a number), a node reading another, outputs.
const char* kPass = R"({
  "doc": "a pass",
  "vars": {"bias": 0, "label": "p", "mode": "fast"},
  "inputs": {"x": {"doc": "the input"}, "c": {"optional": true}},
  "nodes": [
    {"id": "lighting", "type": "test.add", "inputs": {"a": "x", "b": "x", "c": "c"}, "params": {"bias": "${bias}"}},
    {"id": "fit", "type": "test.scale", "inputs": {"x": "lighting.out"}, "params": {"factor": 3}},
    {"id": "typed", "type": "test.typed", "inputs": {"n": "fit.out"},
     "params": {"path": "${graph_dir}/${label}.txt", "mode": "${mode}"}}
  ],
  "outputs": {"out": "fit.out", "sum": "lighting.out", "passed": "x"}
})";

class GraphIncludeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("iif_include_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "parts" / "sub");
    write("parts/pass.json", kPass);
    write("parts/sub/pass.json", kPass);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir_ / name) << text; }

  Graph build(const json& doc, const std::vector<Override>& o = {}) { return build_graph(doc, reg(), o, dir_); }
  std::vector<std::string> errors(const json& doc, const std::vector<Override>& o = {}) {
    std::vector<GraphError> e;
    build_graph(doc, reg(), o, dir_, e);
    std::vector<std::string> s;
    for (auto& x : e) s.push_back(x.str());
    return s;
  }
  std::string part_dir() const { return fs::absolute(dir_ / "parts").string(); }
  fs::path dir_;
};

bool has(const std::vector<std::string>& v, const std::string& text) {
  for (auto& s : v)
    if (s.find(text) != std::string::npos) return true;
  return false;
}
#define EXPECT_ERROR(errors, text) EXPECT_TRUE(has(errors, text)) << "missing error: " << text << "\n" << ::testing::PrintToString(errors)

json including() {
  return json::parse(R"({
    "seed": 5, "vars": {"b": 1},
    "nodes": [
      {"id": "src", "type": "test.const", "params": {"value": 2}},
      {"id": "crf", "graph": "parts/pass.json", "params": {"bias": "${b}", "label": 7, "fit.factor": 5},
       "inputs": {"x": "src.out"}},
      {"id": "final", "graph": "parts/pass.json", "prefix": "",
       "inputs": {"x": "src.out", "c": "crf.out"}},
      {"id": "use", "type": "test.add", "inputs": {"a": "crf.sum", "b": "final.passed"}}
    ],
    "outputs": {"o": "final.out", "s": "crf.sum", "u": "use.out"}})");
}

// What including() expands to, written by hand.
json by_hand(const std::string& part_dir) {
  json d = json::parse(R"({
    "seed": 5, "vars": {"b": 1},
    "nodes": [
      {"id": "src", "type": "test.const", "params": {"value": 2}},
      {"id": "crf_lighting", "type": "test.add", "inputs": {"a": "src.out", "b": "src.out"}, "params": {"bias": "${b}"}},
      {"id": "crf_fit", "type": "test.scale", "inputs": {"x": "crf_lighting.out"}, "params": {"factor": 5}},
      {"id": "crf_typed", "type": "test.typed", "inputs": {"n": "crf_fit.out"}, "params": {"path": "PART/7.txt"}},
      {"id": "lighting", "type": "test.add", "inputs": {"a": "src.out", "b": "src.out", "c": "crf_fit.out"}, "params": {"bias": 0}},
      {"id": "fit", "type": "test.scale", "inputs": {"x": "lighting.out"}, "params": {"factor": 3}},
      {"id": "typed", "type": "test.typed", "inputs": {"n": "fit.out"}, "params": {"path": "PART/p.txt"}},
      {"id": "use", "type": "test.add", "inputs": {"a": "crf_lighting.out", "b": "src.out"}}
    ],
    "outputs": {"o": "fit.out", "s": "crf_lighting.out", "u": "use.out"}})");
  for (auto& n : d["nodes"])
    if (n["type"] == "test.typed") {
      std::string p = n["params"]["path"];
      n["params"]["path"] = part_dir + p.substr(4);
    }
  return d;
}

void expect_same_graph(const Graph& a, const Graph& b) {
  EXPECT_EQ(compute_keys(a), compute_keys(b));
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (const auto& n : a.nodes) {
    const GraphNode* m = b.find(n.id);
    ASSERT_TRUE(m) << n.id;
    EXPECT_EQ(n.seed, m->seed) << n.id;
    EXPECT_EQ(n.params, m->params) << n.id;
    EXPECT_EQ(n.inputs, m->inputs) << n.id;
  }
  EXPECT_EQ(a.outputs, b.outputs);
}

TEST_F(GraphIncludeTest, ExpandsToTheHandWrittenGraphWithItsCacheKeys) {
  Graph inc = build(including()), hand = build(by_hand(part_dir()));
  expect_same_graph(inc, hand);
  EXPECT_EQ(inc.find("crf_typed")->params["path"], part_dir() + "/7.txt");  // ${graph_dir}: the part's folder
  EXPECT_EQ(inc.find("lighting")->inputs.count("c"), 1u);                 // the optional input, given
  EXPECT_EQ(inc.find("crf_lighting")->inputs.count("c"), 0u);             // left out: no wire
  // --set reaches included nodes by their expanded ids, also through a pattern, and a variable of
  // the including graph reaches the include's params.
  std::vector<Override> o{Override::parse("crf_fit.factor=2"), Override::parse("*lighting.bias=4"), Override::parse("b=3")};
  expect_same_graph(build(including(), o), build(by_hand(part_dir()), o));
  EXPECT_NE(compute_keys(build(including(), o)), compute_keys(inc));

  // A string parameter that is exactly "${var}" takes a number as its text, as at the top level.
  write("parts/text.json", R"({"vars": {"l": "x"}, "nodes": [{"id": "t", "type": "test.typed", "params": {"path": "${l}"}}]})");
  Graph t = build(json::parse(R"({"nodes": [{"id": "i", "graph": "parts/text.json", "params": {"l": 7}}], "outputs": {}})"));
  EXPECT_EQ(t.find("i_t")->params["path"], "7");
}

TEST_F(GraphIncludeTest, NestedIncludesPrefixTwiceAndResolvePathsFromEachFile) {
  write("parts/mid.json", R"({"vars": {"k": 0}, "inputs": {"x": "what to pass"},
    "nodes": [{"id": "p", "graph": "sub/pass.json", "params": {"bias": "${k}", "label": "${k}"}, "inputs": {"x": "x"}},
              {"id": "post", "type": "test.scale", "inputs": {"x": "p.out"}}],
    "outputs": {"out": "post.out", "inner": "p.sum"}})");
  json top = json::parse(R"({"nodes": [{"id": "src", "type": "test.const"},
    {"id": "m", "graph": "parts/mid.json", "params": {"k": 2}, "inputs": {"x": "src.out"}}],
    "outputs": {"o": "m.out", "i": "m.inner"}})");
  json hand = json::parse(R"({"nodes": [{"id": "src", "type": "test.const"},
    {"id": "m_p_lighting", "type": "test.add", "inputs": {"a": "src.out", "b": "src.out"}, "params": {"bias": 2}},
    {"id": "m_p_fit", "type": "test.scale", "inputs": {"x": "m_p_lighting.out"}, "params": {"factor": 3}},
    {"id": "m_p_typed", "type": "test.typed", "inputs": {"n": "m_p_fit.out"}, "params": {"path": "X"}},
    {"id": "m_post", "type": "test.scale", "inputs": {"x": "m_p_fit.out"}}],
    "outputs": {"o": "m_post.out", "i": "m_p_lighting.out"}})");
  hand["nodes"][3]["params"]["path"] = part_dir() + "/sub/2.txt";
  expect_same_graph(build(top), build(hand));
}

TEST_F(GraphIncludeTest, ErrorsNameTheFileAndTheJsonPath) {
  json d = including();
  d["nodes"][1]["graph"] = "parts/nope.json";
  EXPECT_ERROR(errors(d), "nodes[1].graph: " + (dir_ / "parts/nope.json").string() + ": cannot open file");

  d = including();
  d["nodes"][1]["params"]["biass"] = 1;
  d["nodes"][1]["params"]["fitt.factor"] = 1;
  d["nodes"][1]["inputs"]["y"] = "src.out";
  d["nodes"][2]["inputs"].erase("x");
  d["nodes"][3]["inputs"]["a"] = "crf.summ";
  auto e = errors(d);
  EXPECT_ERROR(e, "nodes[1].params.biass: parts/pass.json has no variable 'biass' (variables: bias, label, mode;");
  EXPECT_ERROR(e, "nodes[1].params.fitt.factor: no node 'fitt' of parts/pass.json (nodes: lighting, fit, typed)");
  EXPECT_ERROR(e, "nodes[1].inputs.y: parts/pass.json has no input 'y' (inputs: c, x)");
  EXPECT_ERROR(e, "nodes[2].inputs.x: missing input of parts/pass.json (the input)");
  EXPECT_ERROR(e, "nodes[3].inputs.a: 'crf' (parts/pass.json) has no output 'summ' (outputs: out, passed, sum)");

  // Errors inside the included graph: the include's path, the file, the path in the file.
  write("parts/bad.json", R"({"seed": 1, "vars": {"v": null},
    "nodes": [{"id": "n", "type": "test.const", "params": {"value": "${v}"}},
              {"id": "m", "type": "test.scale", "inputs": {"x": "y"}, "params": {"factor": "${w}"}}]})");
  e = errors(json::parse(R"({"nodes": [{"id": "b", "graph": "parts/bad.json"}], "outputs": {}})"));
  EXPECT_ERROR(e, "nodes[0] -> parts/bad.json: seed: an included graph has no seed of its own");
  write("parts/bad.json", R"({"vars": {"v": null},
    "nodes": [{"id": "n", "type": "test.const", "params": {"value": "${v}"}},
              {"id": "m", "type": "test.scale", "inputs": {"x": "y"}, "params": {"factor": "${w}"}}]})");
  e = errors(json::parse(R"({"nodes": [{"id": "b", "graph": "parts/bad.json"}], "outputs": {}})"));
  EXPECT_ERROR(e, "nodes[0] -> parts/bad.json: nodes[0].params.value: variable '${v}' of parts/bad.json has no value");
  EXPECT_ERROR(e, "nodes[0] -> parts/bad.json: nodes[1].params.factor: unknown variable '${w}' of parts/bad.json");
  EXPECT_ERROR(e, "nodes[0] -> parts/bad.json: nodes[1].inputs.x: parts/bad.json declares no input 'y'");
  // Validation errors of expanded nodes carry the same paths; a param the include sets, its own.
  e = errors(json::parse(R"({"nodes": [{"id": "src", "type": "test.const"},
    {"id": "p", "graph": "parts/pass.json", "params": {"fit.factor": "x"}, "inputs": {"x": "src.out"}},
    {"id": "q", "graph": "parts/pass.json", "params": {"label": [1]}, "inputs": {"x": "src.out", "c": "src.outt"}}],
    "outputs": {}})"));
  EXPECT_ERROR(e, "nodes[1].params.fit.factor: expected number, got \"x\"");
  // A bad wire the include gives is the include's mistake, reported once however many nodes read it.
  EXPECT_ERROR(e, "nodes[2].inputs.c: node 'src' (test.const) has no output 'outt'");
  EXPECT_EQ(e.size(), 2u) << ::testing::PrintToString(e);
  e = errors(json::parse(R"({"nodes": [{"id": "src", "type": "test.const"},
    {"id": "p", "graph": "parts/pass.json", "inputs": {"x": "src.outt"}}], "outputs": {}})"));
  EXPECT_EQ(e, std::vector<std::string>{"nodes[1].inputs.x: node 'src' (test.const) has no output 'outt' (outputs: out)"});
  // An include id is not a node: --set says which nodes it stands for.
  EXPECT_ERROR(errors(including(), {Override::parse("crf.factor=1")}),
               "--set crf.factor: no node 'crf' in the graph ('crf' is an include; its nodes are crf_lighting, crf_fit, crf_typed)");
}

TEST_F(GraphIncludeTest, CyclesAndClashesAreErrors) {
  write("parts/a.json", R"({"nodes": [{"id": "b", "graph": "b.json"}]})");
  write("parts/b.json", R"({"nodes": [{"id": "a", "graph": "./a.json"}]})");
  auto e = errors(json::parse(R"({"nodes": [{"id": "a", "graph": "parts/a.json"}], "outputs": {}})"));
  EXPECT_ERROR(e, "nodes[0] -> parts/a.json: nodes[0] -> b.json: nodes[0].graph: include cycle: parts/a.json -> b.json -> ./a.json");

  json d = including();
  d["nodes"][0]["id"] = "crf";  // an include's id names its outputs: no node may have it
  EXPECT_ERROR(errors(d), "nodes[0].id: duplicate id 'crf' (also an include of parts/pass.json)");
  d = including();
  d["nodes"][2]["prefix"] = "crf_";  // two includes expanding to the same ids
  EXPECT_ERROR(errors(d), "nodes[2] -> parts/pass.json: nodes[0].id: duplicate id 'crf_lighting' (first used by nodes[1] -> parts/pass.json: nodes[0])");
  d = including();
  d["inputs"] = json::object();
  EXPECT_ERROR(errors(d), "inputs: only an included graph has inputs");
}

TEST_F(GraphIncludeTest, SweepSwapsNameExpandedNodes) {
  std::ofstream(dir_ / "top.json") << including().dump();
  Sweep sw;
  sw.base_file = dir_ / "top.json";
  sw.base_doc = including();
  SweepVariant v;
  v.swaps["crf_fit"] = json::parse(R"({"type": "test.const", "params": {"value": 1}})");
  Graph g = build_variant_graph(sw, v, reg());
  EXPECT_EQ(g.find("crf_fit")->type, "test.const");
  EXPECT_EQ(g.find("crf_typed")->inputs.at("n"), (PortRef{"crf_fit", "out"}));
}

}  // namespace
}  // namespace iif
