// Building a graph (iif/graph.h) from its JSON document, in pipeline order: expand the includes
// (graph_include.cpp), then parse, override, resolve and wire (the phases below, each a function
// of its own), then order (graph_order.h); build_flat and build_graph at the end call them by
// name. Each phase appends its errors and goes on, so that one pass reports every error (with its
// JSON path) and a user fixes a graph in one edit, not one error per run. What the phases share
// lives beside: parameter checks (graph_params.h), wires (port_ref.h), ${var}
// (graph_substituter.h), overrides and set files (overrides.cpp), message text (error_text.h).
#include "iif/graph.h"

#include <algorithm>
#include <set>

#include "error_text.h"
#include "graph_order.h"
#include "graph_params.h"
#include "graph_substituter.h"
#include "node_id.h"
#include "port_ref.h"

namespace iif {

using nlohmann::json;

GraphValidationError::GraphValidationError(std::vector<GraphError> errors)
    : std::runtime_error([&] {
        std::string s;
        for (size_t i = 0; i < errors.size(); ++i) {
          if (i) s += '\n';
          s += errors[i].str();
        }
        return s;
      }()),
      errors_(std::move(errors)) {}

const GraphNode* Graph::find(std::string_view id) const {
  size_t i = index_of(id);
  return i == npos ? nullptr : &nodes[i];
}

size_t Graph::index_of(std::string_view id) const {
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].id == id) return i;
  return npos;
}

uint64_t derive_node_seed(uint64_t graph_seed, std::string_view node_id) {
  return Hasher().pod(graph_seed).str(node_id).finish().lo;
}

namespace {

// Unknown keys of `obj` (at `path`) are errors: a misspelt key would otherwise be ignored silently.
void check_keys(const json& obj, const std::vector<std::string>& allowed, const std::string& path,
                std::vector<GraphError>& errors) {
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
      errors.push_back({path.empty() ? it.key() : path + "." + it.key(), "unknown key (allowed: " + join(allowed) + ")"});
}

// The names of ports or parameters, to list in a message.
template <class Spec>
std::vector<std::string> names_of(const std::vector<Spec>& specs) {
  std::vector<std::string> names;
  for (const auto& spec : specs) names.push_back(spec.name);
  return names;
}

// A node as parsed, before its parameters and wires are resolved: what the later phases need
// beside the GraphNode.
struct RawNode {
  json raw_params = json::object();                    // as written (or overridden), before ${var}
  std::map<std::string, std::string> override_paths;  // param -> "--set id.param"
  std::set<std::string> text_params;                   // ExpandedGraph::Origin::text_params
  std::map<std::string, std::string> input_paths;      // port -> the include input that wired it
  json inputs = json::object();                        // as written, before ${var}
};

// The parse phase's result: the document's seed and declared variables, and its nodes with
// identity and type (so that wiring errors can name types), in file order.
struct ParsedGraph {
  uint64_t seed = 0;
  json declared = json::object();  // "vars": the file's variable defaults
  std::vector<GraphNode> nodes;    // id, type, def, explicit_seed, path; nothing resolved yet
  std::vector<RawNode> raws;       // one per node
  std::map<std::string, size_t> by_id;
};

// parse: takes one node object of the document; appends it to `p` unless it has no usable id.
void parse_node(const json& n, const std::string& path, const ExpandedGraph::Origin* origin, const Registry& registry,
                ParsedGraph& p, std::vector<GraphError>& errors) {
  if (!n.is_object()) {
    errors.push_back({path, "expected a node object {\"id\", \"type\", \"params\", \"inputs\"}, got " + show(n)});
    return;
  }
  check_keys(n, {"id", "type", "params", "inputs", "seed", "doc"}, path, errors);
  GraphNode node;
  node.path = path;
  if (!n.contains("id") || !n["id"].is_string() || !is_valid_node_id(n["id"].get<std::string>())) {
    errors.push_back({path + ".id", "expected an id of letters, digits, '_' or '-', got " +
                                        (n.contains("id") ? show(n["id"]) : std::string("nothing"))});
    return;
  }
  node.id = n["id"].get<std::string>();
  if (auto it = p.by_id.find(node.id); it != p.by_id.end()) {
    errors.push_back({path + ".id", "duplicate id '" + node.id + "' (first used by " + p.nodes[it->second].path + ")"});
    return;
  }
  if (!n.contains("type") || !n["type"].is_string()) {
    errors.push_back({path + ".type", "expected a node type id string"});
  } else {
    node.type = n["type"].get<std::string>();
    node.def = registry.find_node(node.type);
    if (!node.def) errors.push_back({path + ".type", registry.unknown_node_message(node.type)});
  }
  if (n.contains("seed")) {
    const auto& s = n["seed"];
    if (s.is_number_unsigned() || (s.is_number_integer() && s.get<int64_t>() >= 0))
      node.explicit_seed = s.get<uint64_t>();
    else
      errors.push_back({path + ".seed", "expected integer >= 0, got " + show(s)});
  }
  RawNode raw;
  if (origin) {
    raw.override_paths = origin->param_paths;
    raw.text_params.insert(origin->text_params.begin(), origin->text_params.end());
    raw.input_paths = origin->input_paths;
  }
  if (n.contains("params")) {
    if (n["params"].is_object())
      raw.raw_params = n["params"];
    else
      errors.push_back({path + ".params", "expected an object, got " + show(n["params"])});
  }
  if (n.contains("inputs")) {
    if (n["inputs"].is_object())
      raw.inputs = n["inputs"];
    else
      errors.push_back({path + ".inputs", "expected an object {\"port\": \"node.port\"}, got " + show(n["inputs"])});
  }
  p.by_id[node.id] = p.nodes.size();
  p.nodes.push_back(std::move(node));
  p.raws.push_back(std::move(raw));
}

// parse: takes the document (a JSON object; `expanded` says where each node came from, for
// messages) and checks its keys, "seed", "vars" and "nodes"; gives the nodes unresolved.
ParsedGraph parse_document(const json& doc, const ExpandedGraph& expanded, const Registry& registry,
                           std::vector<GraphError>& errors) {
  ParsedGraph p;
  check_keys(doc, {"seed", "vars", "nodes", "outputs", "doc", "description"}, "", errors);
  if (doc.contains("seed")) {
    const auto& s = doc["seed"];
    if (s.is_number_unsigned() || (s.is_number_integer() && s.get<int64_t>() >= 0))
      p.seed = s.get<uint64_t>();
    else
      errors.push_back({"seed", "expected integer >= 0, got " + show(s)});
  }
  if (doc.contains("vars")) {
    if (doc["vars"].is_object())
      p.declared = doc["vars"];
    else
      errors.push_back({"vars", "expected an object of variable defaults, got " + show(doc["vars"])});
  }
  if (!doc.contains("nodes") || !doc["nodes"].is_array()) {
    errors.push_back({"nodes", "expected an array of nodes"});
    return p;
  }
  const auto& arr = doc["nodes"];
  for (size_t i = 0; i < arr.size(); ++i) {
    const ExpandedGraph::Origin* origin = i < expanded.origins.size() ? &expanded.origins[i] : nullptr;
    const std::string path = origin ? origin->path : "nodes[" + std::to_string(i) + "]";
    parse_node(arr[i], path, origin, registry, p, errors);
  }
  return p;
}

// override: takes the file's variable defaults, ${graph_dir} and the overrides; gives the graph's
// variables: the defaults, then ${graph_dir}, then the overrides without a dot in order (a later
// one wins).
json graph_variables(const json& declared, const std::filesystem::path& graph_dir, const std::vector<Override>& overrides) {
  json vars = declared;
  vars["graph_dir"] = graph_dir.empty() ? std::string(".") : graph_dir.string();
  for (const auto& o : overrides)
    if (o.key.find('.') == std::string::npos) vars[o.key] = o.value;
  return vars;
}

// override: sets one parameter of one node's raw params; messages name it by `where`
// ("--set fit.epochs").
void set_param(RawNode& raw, const std::string& param, const json& value, const std::string& where) {
  raw.raw_params[param] = value;
  raw.override_paths[param] = where;
  raw.text_params.erase(param);
}

// override: takes the parameter overrides (--set node.param=value, set files) and writes them
// into the nodes' raw params, in order (a later one wins). They change the params before
// anything is hashed, so a node's cache key moves only when one of its own parameters does,
// whether the override named it or a pattern matched it.
void apply_param_overrides(const std::vector<Override>& overrides, const ExpandedGraph& expanded, ParsedGraph& p,
                           std::vector<GraphError>& errors) {
  for (const Override& o : overrides) {
    auto dot = o.key.find('.');
    if (dot == std::string::npos) continue;  // a variable: graph_variables
    std::string id = o.key.substr(0, dot), param = o.key.substr(dot + 1);
    if (id.find('*') != std::string::npos) {
      size_t matched = 0;
      for (size_t i = 0; i < p.nodes.size(); ++i)
        if (glob_match(id, p.nodes[i].id)) {
          set_param(p.raws[i], param, o.value, o.where() + " (node '" + p.nodes[i].id + "')");
          ++matched;
        }
      if (matched == 0) {
        std::vector<std::string> known;
        for (const auto& n : p.nodes) known.push_back(n.id);
        errors.push_back({o.where(), "the pattern '" + id + "' matches no node id (nodes: " + join(known) + ")"});
      }
      continue;
    }
    auto it = p.by_id.find(id);
    if (it == p.by_id.end()) {
      std::string hint;
      if (auto inc = expanded.includes.find(id); inc != expanded.includes.end())
        hint = " ('" + id + "' is an include; its nodes are " + join(inc->second) + ")";
      errors.push_back({o.where(), "no node '" + id + "' in the graph" + hint});
      continue;
    }
    set_param(p.raws[it->second], param, o.value, o.where());
  }
}

// resolve: takes one node (of a known type) and its raw params; gives its canonical params:
// substituted, type-checked against its schema, every parameter not given filled with its default.
json resolve_node_params(const GraphNode& node, const RawNode& raw, GraphSubstituter& subst, std::vector<GraphError>& errors) {
  const NodeSchema& schema = node.def->schema;
  json params = json::object();
  for (auto it = raw.raw_params.begin(); it != raw.raw_params.end(); ++it) {
    auto op = raw.override_paths.find(it.key());
    std::string path = op != raw.override_paths.end() ? op->second : node.path + ".params." + it.key();
    const ParamSpec* spec = schema.find_param(it.key());
    if (!spec) {
      errors.push_back({path, "unknown parameter of " + schema.id + " (parameters: " + join(names_of(schema.params)) + ")"});
      continue;
    }
    json v = subst.apply(it.value(), path);
    // An included graph's "${var}" was substituted by the expansion: it was written as a string.
    const json raw_text = raw.text_params.count(it.key()) ? json("${}") : it.value();
    if (auto c = check_param(*spec, v, raw_text, path, errors)) params[spec->name] = *c;
  }
  for (const auto& spec : schema.params) {
    if (params.contains(spec.name) || raw.raw_params.contains(spec.name)) continue;
    if (is_required(spec)) {
      errors.push_back({node.path + ".params." + spec.name,
                        "missing required parameter (" + param_type_text(spec) + (spec.doc.empty() ? "" : ": " + spec.doc) + ")"});
      continue;
    }
    params[spec.name] = canonical_default(spec);
  }
  return params;
}

// resolve: sets every node's seed (its own, else derived from the graph seed) and params (a node
// of an unknown type keeps none).
void resolve_params(ParsedGraph& p, GraphSubstituter& subst, std::vector<GraphError>& errors) {
  for (size_t i = 0; i < p.nodes.size(); ++i) {
    GraphNode& node = p.nodes[i];
    node.seed = node.explicit_seed ? *node.explicit_seed : derive_node_seed(p.seed, node.id);
    if (node.def) node.params = resolve_node_params(node, p.raws[i], subst, errors);
  }
}

// wire: the output port `ref` names, or nullptr with an error when there is none (nullptr
// without one when the producer's type is unknown: that is reported already).
const PortSpec* producer_port(const PortRef& ref, const std::string& path, const ParsedGraph& p,
                              std::vector<GraphError>& errors) {
  auto it = p.by_id.find(ref.node);
  if (it == p.by_id.end()) {
    errors.push_back({path, "no node '" + ref.node + "' in the graph"});
    return nullptr;
  }
  const GraphNode& src = p.nodes[it->second];
  if (!src.def) return nullptr;
  const PortSpec* out = src.def->schema.find_output(ref.port);
  if (!out) {
    errors.push_back({path, "node '" + ref.node + "' (" + src.type + ") has no output '" + ref.port +
                                "' (outputs: " + join(names_of(src.def->schema.outputs)) + ")"});
  }
  return out;
}

// wire: sets each node's inputs (GraphNode::inputs) from its raw inputs after ${var}
// substitution, checked against the ports and types at both ends, and every required input present.
void wire_inputs(ParsedGraph& p, GraphSubstituter& subst, std::vector<GraphError>& errors) {
  for (size_t i = 0; i < p.nodes.size(); ++i) {
    GraphNode& node = p.nodes[i];
    const RawNode& raw = p.raws[i];
    const json inputs = subst.apply(raw.inputs, node.path + ".inputs");
    for (auto it = inputs.begin(); it != inputs.end(); ++it) {
      std::string path = node.path + ".inputs." + it.key();
      const PortSpec* in = node.def ? node.def->schema.find_input(it.key()) : nullptr;
      // A wire an include gave: a mistake in it is the include's (nodes[6].inputs.gbuffers).
      if (auto bound = raw.input_paths.find(it.key()); bound != raw.input_paths.end() && in) path = bound->second;
      if (node.def && !in) {
        errors.push_back({path, "unknown input port of " + node.type + " (inputs: " + join(names_of(node.def->schema.inputs)) + ")"});
        continue;
      }
      auto ref = parse_ref(it.value(), path, errors);
      if (!ref) continue;
      const PortSpec* out = producer_port(*ref, path, p, errors);
      if (in && out && !types_match(out->type, in->type))
        errors.push_back({path, "type mismatch: " + ref->str() + " is " + out->type + ", input '" + in->name +
                                    "' expects " + in->type});
      node.inputs[it.key()] = *ref;
    }
    if (node.def)
      for (const auto& in : node.def->schema.inputs)
        if (in.required && !node.inputs.count(in.name))
          errors.push_back({node.path + ".inputs." + in.name, "missing required input (" + in.type +
                                                                  (in.doc.empty() ? "" : ": " + in.doc) + ")"});
  }
}

// wire: takes the document's "outputs"; gives them (name -> port, file order), each checked to
// name an output port.
std::vector<std::pair<std::string, PortRef>> wire_outputs(const json& doc, const ParsedGraph& p, GraphSubstituter& subst,
                                                          std::vector<GraphError>& errors) {
  std::vector<std::pair<std::string, PortRef>> outputs;
  if (!doc.contains("outputs")) {
    errors.push_back({"outputs", "missing: a graph names its outputs, {\"name\": \"node.port\"}"});
    return outputs;
  }
  const json outs = subst.apply(doc["outputs"], "outputs");
  if (!outs.is_object()) {
    errors.push_back({"outputs", "expected an object {\"name\": \"node.port\"}, got " + show(outs)});
    return outputs;
  }
  for (auto it = outs.begin(); it != outs.end(); ++it) {
    std::string path = "outputs." + it.key();
    auto ref = parse_ref(it.value(), path, errors);
    if (!ref) continue;
    producer_port(*ref, path, p, errors);
    outputs.emplace_back(it.key(), *ref);
  }
  return outputs;
}

// wire, last: takes the overrides and the variables declared and `referenced`; reports a variable
// override that names neither (a typo). Only known once every ${var} has been substituted.
void check_variable_overrides(const std::vector<Override>& overrides, const json& declared,
                              const std::set<std::string>& referenced, std::vector<GraphError>& errors) {
  for (const auto& o : overrides)
    if (o.key.find('.') == std::string::npos && !declared.contains(o.key) && !referenced.count(o.key))
      errors.push_back({o.where(), "unknown variable (variables: " + join(keys_of(declared)) + ")"});
}

// Whether expand_includes has anything to do: without includes the document is built as it is
// (no copy: building a 1000-node graph is benchmarked, bench/engine).
bool has_includes(const json& doc) {
  if (!doc.is_object() || doc.contains("inputs")) return doc.is_object();
  if (!doc.contains("nodes") || !doc["nodes"].is_array()) return false;
  return std::any_of(doc["nodes"].begin(), doc["nodes"].end(), [](const json& n) { return n.is_object() && n.contains("graph"); });
}

// All phases after the expansion: takes a document without includes (`expanded` says where its
// nodes came from; empty for a document that had none), gives the graph in topological order.
Graph build_flat(const json& doc, const ExpandedGraph& expanded, const Registry& registry,
                 const std::vector<Override>& overrides, const std::filesystem::path& graph_dir,
                 std::vector<GraphError>& errors) {
  Graph g;
  if (!doc.is_object()) {
    errors.push_back({"", "a graph is a JSON object with \"nodes\" and \"outputs\", got " + show(doc)});
    return g;
  }
  ParsedGraph p = parse_document(doc, expanded, registry, errors);
  g.seed = p.seed;
  g.vars = graph_variables(p.declared, graph_dir, overrides);
  apply_param_overrides(overrides, expanded, p, errors);
  GraphSubstituter subst(g.vars, errors);
  resolve_params(p, subst, errors);
  wire_inputs(p, subst, errors);
  g.outputs = wire_outputs(doc, p, subst, errors);
  check_variable_overrides(overrides, p.declared, subst.referenced(), errors);
  for (size_t i : topological_order(p.nodes, p.by_id, errors)) g.nodes.push_back(std::move(p.nodes[i]));
  return g;
}

}  // namespace

// The pipeline: expand the includes (graph_include.cpp), then build_flat.
Graph build_graph(const json& doc, const Registry& registry, const std::vector<Override>& overrides,
                  const std::filesystem::path& graph_dir, std::vector<GraphError>& errors) {
  static const ExpandedGraph no_includes;
  if (!has_includes(doc)) return build_flat(doc, no_includes, registry, overrides, graph_dir, errors);
  const size_t before = errors.size();
  ExpandedGraph expanded = expand_includes(doc, graph_dir, errors);
  // A broken include would leave every wire to it dangling: report the include alone.
  Graph g = errors.size() > before ? Graph{} : build_flat(expanded.doc, expanded, registry, overrides, graph_dir, errors);
  // A wire an include gives to several of its nodes is one mistake: report it once.
  std::set<std::string> seen;
  auto first = std::remove_if(errors.begin() + static_cast<std::ptrdiff_t>(before), errors.end(),
                              [&](const GraphError& e) { return !seen.insert(e.str()).second; });
  errors.erase(first, errors.end());
  return g;
}

Graph build_graph(const ExpandedGraph& expanded, const Registry& registry, const std::vector<Override>& overrides,
                  const std::filesystem::path& graph_dir, std::vector<GraphError>& errors) {
  return build_flat(expanded.doc, expanded, registry, overrides, graph_dir, errors);
}

Graph build_graph(const json& doc, const Registry& registry, const std::vector<Override>& overrides,
                  const std::filesystem::path& graph_dir) {
  std::vector<GraphError> errors;
  Graph g = build_graph(doc, registry, overrides, graph_dir, errors);
  if (!errors.empty()) throw GraphValidationError(std::move(errors));
  return g;
}

Graph load_graph(const std::filesystem::path& file, const Registry& registry, const std::vector<Override>& overrides) {
  json doc = read_json_file(file);
  std::filesystem::path dir = std::filesystem::absolute(file).parent_path();
  Graph g = build_graph(doc, registry, overrides, dir);
  g.file = file;
  return g;
}

}  // namespace iif