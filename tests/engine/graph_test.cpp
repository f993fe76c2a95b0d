// Graph parsing, substitution, overrides, and every validation error with its JSON path.
#include "iif/graph.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "test_nodes.h"

namespace iif {
namespace {

using nlohmann::json;

const Registry& reg() {
  static Registry r = testing::test_registry();
  return r;
}

json chain() {
  return json::parse(R"({
    "seed": 7, "vars": {"v": 3, "name": "x"},
    "nodes": [
      {"id": "a", "type": "test.const", "params": {"value": "${v}"}},
      {"id": "b", "type": "test.const", "params": {"value": 4}},
      {"id": "s", "type": "test.add", "inputs": {"a": "a.out", "b": "b.out"}},
      {"id": "t", "type": "test.typed", "params": {"path": "${graph_dir}/${name}.txt"}}
    ],
    "outputs": {"sum": "s.out", "typed": "t.out"}})");
}

std::vector<std::string> errors_of(const json& doc, const std::vector<Override>& o = {}) {
  std::vector<GraphError> errors;
  build_graph(doc, reg(), o, "/g", errors);
  std::vector<std::string> s;
  for (auto& e : errors) s.push_back(e.str());
  return s;
}

bool has(const std::vector<std::string>& v, const std::string& text) {
  for (auto& s : v)
    if (s.find(text) != std::string::npos) return true;
  return false;
}

#define EXPECT_ERROR(errors, text) EXPECT_TRUE(has(errors, text)) << "missing error: " << text << "\n" << ::testing::PrintToString(errors)

TEST(Graph, ParsesSubstitutesAndFillsDefaults) {
  Graph g = build_graph(chain(), reg(), {}, "/g");
  ASSERT_EQ(g.nodes.size(), 4u);
  EXPECT_EQ(g.seed, 7u);
  const GraphNode* a = g.find("a");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->params["value"], json(3.0));  // whole-string ${v} keeps the number
  EXPECT_EQ(g.find("t")->params["path"], "/g/x.txt");
  EXPECT_EQ(g.find("t")->params["epochs"], 10);  // default
  EXPECT_EQ(g.find("s")->inputs.at("a"), (PortRef{"a", "out"}));
  EXPECT_EQ(g.outputs.size(), 2u);
  EXPECT_EQ(a->seed, derive_node_seed(7, "a"));
  // Producers before consumers.
  EXPECT_LT(g.index_of("a"), g.index_of("s"));
  EXPECT_LT(g.index_of("b"), g.index_of("s"));
}

TEST(Graph, OverridesSetVariablesAndParameters) {
  Graph g = build_graph(chain(), reg(), {Override::parse("v=5"), Override::parse("s.bias=0.25"), Override::parse("name=y z")},
                        "/g");
  EXPECT_EQ(g.find("a")->params["value"], json(5.0));
  EXPECT_EQ(g.find("s")->params["bias"], json(0.25));
  EXPECT_EQ(g.find("t")->params["path"], "/g/y z.txt");
  EXPECT_EQ(Override::parse("k=[1,2]").value, json::parse("[1,2]"));
  EXPECT_EQ(Override::parse("k=abc").value, json("abc"));
  EXPECT_THROW(Override::parse("novalue"), std::invalid_argument);
}

TEST(Graph, NodeSeedOverridesDerivedSeed) {
  json d = chain();
  d["nodes"][0]["seed"] = 42;
  Graph g = build_graph(d, reg(), {}, "/g");
  EXPECT_EQ(g.find("a")->seed, 42u);
}

TEST(Graph, StringParameterAcceptsNumericVariable) {
  json d = chain();
  d["nodes"][3]["params"]["path"] = "${v}";
  Graph g = build_graph(d, reg(), {}, "/g");
  EXPECT_EQ(g.find("t")->params["path"], "3");
}

TEST(GraphValidation, UnknownNodeType) {
  json d = chain();
  d["nodes"][1]["type"] = "test.nope";
  EXPECT_ERROR(errors_of(d), "nodes[1].type: unknown node type 'test.nope'");
}

TEST(GraphValidation, UnknownAndMistypedParameters) {
  json d = chain();
  d["nodes"][3]["params"]["bogus"] = 1;
  d["nodes"][3]["params"]["flag"] = "yes";
  d["nodes"][3]["params"]["rate"] = "fast";
  auto e = errors_of(d);
  EXPECT_ERROR(e, "nodes[3].params.bogus: unknown parameter of test.typed");
  EXPECT_ERROR(e, "nodes[3].params.flag: expected boolean, got \"yes\"");
  EXPECT_ERROR(e, "nodes[3].params.rate: expected number in [0, 1], got \"fast\"");
}

TEST(GraphValidation, OutOfRangeAndBadEnum) {
  json d = chain();
  d["nodes"][3]["params"]["epochs"] = -3;
  d["nodes"][3]["params"]["rate"] = 1.5;
  d["nodes"][3]["params"]["mode"] = "slow";
  d["nodes"][3]["params"]["path"] = 3.5;
  auto e = errors_of(d);
  EXPECT_ERROR(e, "nodes[3].params.epochs: expected integer in [1, 1000], got -3");
  EXPECT_ERROR(e, "nodes[3].params.rate: expected number in [0, 1], got 1.5");
  EXPECT_ERROR(e, "nodes[3].params.mode: expected one of \"fast\", \"exact\", got \"slow\"");
  EXPECT_ERROR(e, "nodes[3].params.path: expected string, got 3.5");
  d["nodes"][3]["params"]["epochs"] = 2.5;
  EXPECT_ERROR(errors_of(d), "nodes[3].params.epochs: expected integer in [1, 1000], got 2.5");
}

TEST(GraphValidation, MissingRequiredParameter) {
  json d = chain();
  d["nodes"][3]["params"].erase("path");
  EXPECT_ERROR(errors_of(d), "nodes[3].params.path: missing required parameter");
}

TEST(GraphValidation, OverrideErrorsNameTheSetOption) {
  auto e = errors_of(chain(), {Override::parse("t.epochs=0"), Override::parse("zz.k=1"), Override::parse("typo=1")});
  EXPECT_ERROR(e, "--set t.epochs: expected integer in [1, 1000], got 0");
  EXPECT_ERROR(e, "--set zz.k: no node 'zz' in the graph");
  EXPECT_ERROR(e, "--set typo: unknown variable");
}

TEST(GraphValidation, UnknownVariable) {
  json d = chain();
  d["nodes"][3]["params"]["path"] = "${nothere}/x";
  EXPECT_ERROR(errors_of(d), "nodes[3].params.path: unknown variable '${nothere}'");
}

TEST(GraphValidation, MissingRequiredInput) {
  json d = chain();
  d["nodes"][2]["inputs"].erase("b");
  EXPECT_ERROR(errors_of(d), "nodes[2].inputs.b: missing required input (Number)");
}

TEST(GraphValidation, UnknownPortsAndNodes) {
  json d = chain();
  d["nodes"][2]["inputs"]["zz"] = "a.out";
  d["nodes"][2]["inputs"]["a"] = "a.nope";
  d["nodes"][2]["inputs"]["b"] = "ghost.out";
  d["nodes"][2]["inputs"]["c"] = "noport";
  auto e = errors_of(d);
  EXPECT_ERROR(e, "nodes[2].inputs.zz: unknown input port of test.add");
  EXPECT_ERROR(e, "nodes[2].inputs.a: node 'a' (test.const) has no output 'nope' (outputs: out)");
  EXPECT_ERROR(e, "nodes[2].inputs.b: no node 'ghost' in the graph");
  EXPECT_ERROR(e, "nodes[2].inputs.c: expected \"node.port\", got \"noport\"");
}

TEST(GraphValidation, PortTypeMismatchAndAny) {
  json d = chain();
  d["nodes"].push_back({{"id", "ten"}, {"type", "test.tensor"}});
  d["nodes"][2]["inputs"]["a"] = "ten.out";
  EXPECT_ERROR(errors_of(d), "nodes[2].inputs.a: type mismatch: ten.out is Tensor, input 'a' expects Number");
  // test.fail's input is Any: it accepts a tensor.
  json ok = chain();
  ok["nodes"].push_back({{"id", "ten"}, {"type", "test.tensor"}});
  ok["nodes"].push_back({{"id", "f"}, {"type", "test.fail"}, {"inputs", {{"x", "ten.out"}}}});
  EXPECT_TRUE(errors_of(ok).empty()) << ::testing::PrintToString(errors_of(ok));
}

TEST(GraphValidation, CycleNamesItsNodes) {
  json d = json::parse(R"({"nodes": [
      {"id": "src", "type": "test.const"},
      {"id": "p", "type": "test.add", "inputs": {"a": "src.out", "b": "r.out"}},
      {"id": "q", "type": "test.scale", "inputs": {"x": "p.out"}},
      {"id": "r", "type": "test.scale", "inputs": {"x": "q.out"}}],
    "outputs": {"o": "r.out"}})");
  auto e = errors_of(d);
  ASSERT_EQ(e.size(), 1u) << ::testing::PrintToString(e);
  EXPECT_ERROR(e, "nodes: cycle: ");
  EXPECT_TRUE(has(e, "p -> q -> r -> p") || has(e, "q -> r -> p -> q") || has(e, "r -> p -> q -> r")) << e[0];
}

TEST(GraphValidation, DanglingOutputAndDuplicateId) {
  json d = chain();
  d["outputs"]["lost"] = "nobody.out";
  d["outputs"]["badport"] = "s.nope";
  d["nodes"].push_back({{"id", "a"}, {"type", "test.const"}});
  auto e = errors_of(d);
  EXPECT_ERROR(e, "outputs.lost: no node 'nobody' in the graph");
  EXPECT_ERROR(e, "outputs.badport: node 's' (test.add) has no output 'nope'");
  EXPECT_ERROR(e, "nodes[4].id: duplicate id 'a' (first used by nodes[0])");
}

TEST(GraphValidation, CollectsEveryErrorAtOnce) {
  json d = chain();
  d["nodes"][0]["type"] = "test.nope";
  d["nodes"][3]["params"]["epochs"] = 0;
  d["outputs"]["x"] = "y.z";
  d["bogus"] = 1;
  auto e = errors_of(d);
  EXPECT_GE(e.size(), 4u);
  EXPECT_ERROR(e, "bogus: unknown key");
  try {
    build_graph(d, reg(), {}, "/g");
    FAIL() << "expected GraphValidationError";
  } catch (const GraphValidationError& err) {
    EXPECT_EQ(err.errors().size(), e.size());
    EXPECT_NE(std::string(err.what()).find("nodes[0].type"), std::string::npos);
  }
}

TEST(GraphValidation, StructuralErrors) {
  EXPECT_ERROR(errors_of(json::array()), "a graph is a JSON object");
  EXPECT_ERROR(errors_of(json::parse(R"({"nodes": {}, "outputs": {}})")), "nodes: expected an array of nodes");
  EXPECT_ERROR(errors_of(json::parse(R"({"nodes": [{"id": "a.b", "type": "test.const"}], "outputs": {}})")),
               "nodes[0].id: expected an id");
  EXPECT_ERROR(errors_of(json::parse(R"({"nodes": [], "seed": -1, "outputs": {}})")), "seed: expected integer >= 0");
  EXPECT_ERROR(errors_of(json::parse(R"({"nodes": []})")), "outputs: missing");
}

TEST(GraphValidation, ValidateParamsForSingleNodes) {
  const NodeDef* def = reg().find_node("test.typed");
  auto p = validate_params(def->schema, {{"path", "p"}});
  EXPECT_EQ(p["mode"], "fast");
  EXPECT_THROW(validate_params(def->schema, {{"path", "p"}, {"epochs", 0}}), GraphValidationError);
}

// ---- Pattern keys: a node part with `*` sets every node whose id matches.

json passes() {
  return json::parse(R"({
    "nodes": [
      {"id": "crf_lighting", "type": "test.const", "params": {"value": 1}},
      {"id": "lighting", "type": "test.const", "params": {"value": 2}},
      {"id": "light", "type": "test.const", "params": {"value": 3}},
      {"id": "s", "type": "test.add", "inputs": {"a": "lighting.out", "b": "crf_lighting.out"}}
    ],
    "outputs": {"s": "s.out", "l": "light.out"}})");
}

TEST(Glob, StarMatchesAnyRunOfCharacters) {
  EXPECT_TRUE(glob_match("*lighting", "lighting"));
  EXPECT_TRUE(glob_match("*lighting", "crf_lighting"));
  EXPECT_FALSE(glob_match("*lighting", "lighting2"));
  EXPECT_TRUE(glob_match("crf_*", "crf_fit"));
  EXPECT_FALSE(glob_match("crf_*", "crf"));
  EXPECT_TRUE(glob_match("*", ""));
  EXPECT_TRUE(glob_match("a*c", "ac"));
  EXPECT_TRUE(glob_match("a*c", "abbbc"));
  EXPECT_FALSE(glob_match("a*c", "abd"));
  EXPECT_TRUE(glob_match("*a*a", "banana"));  // needs the backtrack to the last '*'
  EXPECT_FALSE(glob_match("*a*b", "banana"));
  EXPECT_TRUE(glob_match("a**b", "ab"));
  EXPECT_TRUE(glob_match("exact", "exact"));
  EXPECT_FALSE(glob_match("exact", "exac"));
}

TEST(Graph, PatternKeySetsEveryMatchingNodeAndOnlyThose) {
  Graph g = build_graph(passes(), reg(), {Override::parse("*lighting.value=5")});
  EXPECT_EQ(g.find("crf_lighting")->params["value"], json(5.0));
  EXPECT_EQ(g.find("lighting")->params["value"], json(5.0));
  EXPECT_EQ(g.find("light")->params["value"], json(3.0));  // "*lighting" does not match "light"
  // Later wins, whichever of the two is the pattern.
  g = build_graph(passes(), reg(), {Override::parse("*lighting.value=5"), Override::parse("lighting.value=7")});
  EXPECT_EQ(g.find("lighting")->params["value"], json(7.0));
  EXPECT_EQ(g.find("crf_lighting")->params["value"], json(5.0));
  g = build_graph(passes(), reg(), {Override::parse("lighting.value=7"), Override::parse("*lighting.value=5")});
  EXPECT_EQ(g.find("lighting")->params["value"], json(5.0));
}

TEST(GraphValidation, PatternErrorsNameTheKey) {
  auto e = errors_of(passes(), {Override::parse("*ghost*.value=1")});
  EXPECT_ERROR(e, "--set *ghost*.value: the pattern '*ghost*' matches no node id (nodes: crf_lighting, lighting, light, s)");
  // A matched node without the parameter is an error naming the key and the node.
  e = errors_of(passes(), {Override::parse("*.value=1")});
  EXPECT_ERROR(e, "--set *.value (node 's'): unknown parameter of test.add");
  EXPECT_EQ(e.size(), 1u) << ::testing::PrintToString(e);
  e = errors_of(passes(), {Override::parse("*light*.value=\"x\"")});
  EXPECT_ERROR(e, "--set *light*.value (node 'light'): expected number");
}

// ---- Set files: named sets of overrides in one JSON file.

class SetFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("iif_setfile_test_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "sets");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }
  // The message of what read_set_file throws ("" when it does not).
  static std::string read_error(const std::filesystem::path& f) {
    try {
      read_set_file(f);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  std::filesystem::path dir_;
};

TEST_F(SetFileTest, AppliesLikeSetOptions) {
  auto f = write("sets/a.json", R"({"doc": "a named set", "v": 5, "s.bias": 0.25, "name": "${set_dir}/y",
                                    "*.value": 9})");
  std::vector<Override> o = read_set_file(f);
  ASSERT_EQ(o.size(), 4u);  // "doc" is not an override
  EXPECT_EQ(o[0].source, "set file " + f.string());
  EXPECT_EQ(o[0].key, "*.value");  // patterns first: an exact key of the same file wins over them
  json d = chain();
  d["nodes"][3]["params"]["path"] = "${name}.txt";
  o.erase(o.begin());  // "*.value" would also hit the add node (an error, tested below)
  Graph g = build_graph(d, reg(), o, "/g");
  EXPECT_EQ(g.find("a")->params["value"], json(5.0));
  EXPECT_EQ(g.find("s")->params["bias"], json(0.25));
  EXPECT_EQ(g.find("t")->params["path"], (dir_ / "sets").string() + "/y.txt");  // ${set_dir}
  // The same values as --set give the same parameters, hence the same cache keys.
  Graph same = build_graph(d, reg(), {Override::parse("v=5"), Override::parse("s.bias=0.25"),
                                      Override::parse("name=" + (dir_ / "sets").string() + "/y")}, "/g");
  for (const auto& n : g.nodes) EXPECT_EQ(n.params.dump(), same.find(n.id)->params.dump()) << n.id;
}

TEST_F(SetFileTest, LaterWins) {
  auto a = write("sets/a.json", R"({"s.bias": 1, "v": 2})");
  auto b = write("sets/b.json", R"({"s.bias": 3})");
  std::vector<Override> o = read_set_file(a);
  for (auto& x : read_set_file(b)) o.push_back(x);
  Graph g = build_graph(chain(), reg(), o, "/g");
  EXPECT_EQ(g.find("s")->params["bias"], json(3.0));  // b after a
  EXPECT_EQ(g.find("a")->params["value"], json(2.0));
  o.push_back(Override::parse("s.bias=4"));  // --set after the set files
  g = build_graph(chain(), reg(), o, "/g");
  EXPECT_EQ(g.find("s")->params["bias"], json(4.0));
}

TEST_F(SetFileTest, WithinOneFileAnExactKeyWinsOverAPattern) {
  // Whatever order the keys are written in: the file is an object, not a list.
  auto f = write("sets/p.json", R"({"lighting.value": 7, "*lighting.value": 5})");
  Graph g = build_graph(passes(), reg(), read_set_file(f));
  EXPECT_EQ(g.find("lighting")->params["value"], json(7.0));
  EXPECT_EQ(g.find("crf_lighting")->params["value"], json(5.0));
}

TEST_F(SetFileTest, BadFilesNameTheFile) {
  auto missing = dir_ / "sets/nope.json";
  std::string m = read_error(missing);
  EXPECT_NE(m.find("set file " + missing.string() + ": cannot open file"), std::string::npos) << m;
  auto bad = write("sets/bad.json", R"({"s.bias": 1,})");
  m = read_error(bad);
  EXPECT_NE(m.find("set file " + bad.string() + ": invalid JSON"), std::string::npos) << m;
  auto arr = write("sets/arr.json", R"(["s.bias=1"])");
  m = read_error(arr);
  EXPECT_NE(m.find("set file " + arr.string() + ": expected a JSON object of overrides"), std::string::npos) << m;
  auto doc = write("sets/doc.json", R"({"doc": 3})");
  m = read_error(doc);
  EXPECT_NE(m.find("set file " + doc.string() + ": \"doc\": expected a string"), std::string::npos) << m;
  auto dot = write("sets/dot.json", R"({".bias": 3})");
  m = read_error(dot);
  EXPECT_NE(m.find("set file " + dot.string() + ": key '.bias'"), std::string::npos) << m;
}

TEST_F(SetFileTest, KeysThatNameNothingAreErrorsNamingFileAndKey) {
  auto f = write("sets/typos.json", R"({"zz.k": 1, "s.nope": 2, "typo": 3, "t.epochs": 0, "*q*.value": 1})");
  auto e = errors_of(chain(), read_set_file(f));
  const std::string at = "set file " + f.string() + ": ";
  EXPECT_ERROR(e, at + "zz.k: no node 'zz' in the graph");
  EXPECT_ERROR(e, at + "s.nope: unknown parameter of test.add");
  EXPECT_ERROR(e, at + "typo: unknown variable");
  EXPECT_ERROR(e, at + "t.epochs: expected integer in [1, 1000], got 0");
  EXPECT_ERROR(e, at + "*q*.value: the pattern '*q*' matches no node id");
  EXPECT_EQ(e.size(), 5u) << ::testing::PrintToString(e);
}

}  // namespace
}  // namespace iif
