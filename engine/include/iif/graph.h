// Graphs: the JSON pipeline format (docs/graph-format.md), parsed, with `${var}` substitution and
// `--set` overrides applied, and validated against the registry. Validation collects every error
// with its JSON path instead of stopping at the first one.
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "iif/registry.h"

namespace iif {

// "node.port" on the wire.
struct PortRef {
  std::string node, port;
  std::string str() const { return node + "." + port; }
  friend bool operator==(const PortRef&, const PortRef&) = default;
};

struct GraphNode {
  std::string id;
  std::string type;
  nlohmann::json params;                   // validated: every declared parameter, defaults filled in
  std::map<std::string, PortRef> inputs;   // input port -> producer
  std::optional<uint64_t> explicit_seed;   // "seed" in the node's JSON
  uint64_t seed = 0;                       // what NodeContext::seed() returns
  const NodeDef* def = nullptr;
  std::string path;                        // JSON path, "nodes[2]", for messages
};

struct Graph {
  uint64_t seed = 0;
  nlohmann::json vars = nlohmann::json::object();  // effective values (file defaults + overrides)
  std::vector<GraphNode> nodes;                    // topological order (producers first)
  std::vector<std::pair<std::string, PortRef>> outputs;  // graph output name -> port, file order
  std::filesystem::path file;                      // empty when built from a JSON document in memory

  const GraphNode* find(std::string_view id) const;
  size_t index_of(std::string_view id) const;  // npos when absent
  static constexpr size_t npos = static_cast<size_t>(-1);
};

struct GraphError {
  std::string path;  // "nodes[2].params.epochs", "outputs.albedo", "--set ngp.epochs"
  std::string message;
  std::string str() const { return path.empty() ? message : path + ": " + message; }
};

// Thrown by load_graph / build_graph: every validation error, one per line in what().
class GraphValidationError : public std::runtime_error {
 public:
  explicit GraphValidationError(std::vector<GraphError> errors);
  const std::vector<GraphError>& errors() const { return errors_; }

 private:
  std::vector<GraphError> errors_;
};

// One `--set key=value`. A key with a dot overrides a node parameter ("ngp.epochs"); a key
// without one sets a variable ("scene"). The value is parsed as JSON when it parses, else it is
// taken as a string ("--set scene=rooms/a" and "--set ngp.epochs=5" both do what they look like).
// A node part with `*` is a pattern: "*lighting.spp" sets `spp` of every node whose id matches
// (`lighting`, `crf_lighting`); a pattern that matches no node is an error.
// Overrides apply in order, so a later one for the same parameter or variable wins.
struct Override {
  std::string key;
  nlohmann::json value;
  // Where it came from, for messages: empty for `--set` and a sweep's "set", else
  // "set file <path>".
  std::string source;

  static Override parse(std::string_view key_equals_value);  // throws std::invalid_argument
  // How messages name it: "--set ngp.epochs" or "set file sets/demo.json: ngp.epochs".
  std::string where() const { return source.empty() ? "--set " + key : source + ": " + key; }
};

// Set files: a named set of overrides in one JSON object, the same keys and values as `--set`
// and a sweep's "set", plus an optional "doc" string:
//   {"doc": "NGP budget scaled to the demo scene", "fuse.batch": 16384, "*lighting.spp": 64}
// `${set_dir}` in a string value is the set file's folder. Keys are checked against the graph
// when it is built (errors name the set file and the key); the file itself is checked here.
// Throws std::runtime_error naming the file (missing, invalid JSON, not an object, bad "doc").
std::vector<Override> read_set_file(const std::filesystem::path& file);
// The same for a document already read; `file` names it in messages and gives ${set_dir}.
std::vector<Override> set_file_overrides(const nlohmann::json& doc, const std::filesystem::path& file);

// Glob match with `*` (any run of characters, also none) as the only wildcard.
bool glob_match(std::string_view pattern, std::string_view text);
// "node.param" whose node part has a `*`.
bool is_pattern_key(std::string_view key);

// Reads a JSON file; throws std::runtime_error naming the file and the parse position.
nlohmann::json read_json_file(const std::filesystem::path& file);

// Included graphs (docs/graph-format.md, "Including graphs"): a node {"id", "graph": FILE, ...}
// stands for FILE's nodes, copied in under prefixed ids ("<id>_<inner>" unless "prefix" says
// otherwise), with FILE's variables and its nodes' parameters set from the node's "params", its
// declared inputs wired from the node's "inputs", and its outputs reachable as "<id>.<output>".
// Expansion happens before anything else, so an expanded graph is exactly the graph one would
// write by hand: same ids, params, wires, seeds, and so the same cache keys.
struct ExpandedGraph {
  // Where an expanded node came from, for messages: "nodes[6] -> parts/pass.json: nodes[1]";
  // its parameters set by the including node's params ("nodes[6].params.lighting.x").
  struct Origin {
    std::string path;
    std::map<std::string, std::string> param_paths;
    // Parameters written as a string "${var}" whose variable of the included graph had a number
    // or boolean: a string parameter takes such a value as text, as it does for a top-level var.
    std::vector<std::string> text_params;
    // Inputs wired by an include's "inputs" (an input of the included graph): port -> the JSON
    // path of that wire ("nodes[6].inputs.gbuffers"), where a mistake in it is reported.
    std::map<std::string, std::string> input_paths;
  };
  nlohmann::json doc;           // the graph with every include replaced by its nodes
  std::vector<Origin> origins;  // one per doc["nodes"][i]
  // Top-level include id -> the ids of the nodes it expanded to (for "--set crf.x" hints).
  std::map<std::string, std::vector<std::string>> includes;
};

// Expands every include of `doc` (recursively; FILE is relative to `graph_dir`, the including
// file's folder). Errors (missing file, cycle, unknown variable / input / output of an included
// graph) name the file and the JSON path; the document is only usable when there are none.
ExpandedGraph expand_includes(const nlohmann::json& doc, const std::filesystem::path& graph_dir,
                              std::vector<GraphError>& errors);

// Builds and validates a graph from a JSON document. `graph_dir` is the value of the built-in
// variable ${graph_dir}. Throws GraphValidationError listing every problem.
Graph build_graph(const nlohmann::json& doc, const Registry& registry, const std::vector<Override>& overrides = {},
                  const std::filesystem::path& graph_dir = {});
// Same, but returns the errors instead of throwing (the graph is only usable when none).
Graph build_graph(const nlohmann::json& doc, const Registry& registry, const std::vector<Override>& overrides,
                  const std::filesystem::path& graph_dir, std::vector<GraphError>& errors);

// Same, from a document whose includes are expanded already (a sweep swaps nodes in between).
Graph build_graph(const ExpandedGraph& expanded, const Registry& registry, const std::vector<Override>& overrides,
                  const std::filesystem::path& graph_dir, std::vector<GraphError>& errors);

// read_json_file + build_graph with ${graph_dir} = the file's folder.
Graph load_graph(const std::filesystem::path& file, const Registry& registry,
                 const std::vector<Override>& overrides = {});

// Checks parameters against a schema and fills in defaults, exactly as a graph does.
// Throws GraphValidationError (paths "params.<name>").
nlohmann::json validate_params(const NodeSchema& schema, const nlohmann::json& params);

// The seed a node sees when the graph does not give it one: a mix of the graph seed and the id,
// so that two nodes of one type draw different random numbers.
uint64_t derive_node_seed(uint64_t graph_seed, std::string_view node_id);

}  // namespace iif
