// Graph parsing and validation. One pass collects every error (with its JSON path) so that a
// user fixes a graph in one edit, not one error per run.
#include "iif/graph.h"
#include "node_id.h"
#include "substitute.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace iif {
namespace {

using nlohmann::json;

std::string fmt_num(double v) {
  if (std::isfinite(v) && std::floor(v) == v && std::fabs(v) < 1e15) return std::to_string(static_cast<int64_t>(v));
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s.empty() ? "none" : s;
}

// ${name} substitution. A string that is exactly "${name}" becomes the variable's JSON value
// (so "epochs": "${epochs}" stays a number); inside a longer string the value is spliced as text.
class Substituter {
 public:
  Substituter(const json& vars, std::vector<GraphError>& errors) : vars_(vars), errors_(errors) {}

  json apply(const json& v, const std::string& path) {
    return substitute_variables(v, path, [this](const std::string& name, const std::string& p) { return lookup(name, p); },
                                errors_);
  }
  const std::set<std::string>& referenced() const { return referenced_; }

 private:
  const json* lookup(const std::string& name, const std::string& path) {
    referenced_.insert(name);
    auto it = vars_.find(name);
    if (it == vars_.end()) {
      std::vector<std::string> known;
      for (auto k = vars_.begin(); k != vars_.end(); ++k) known.push_back(k.key());
      errors_.push_back({path, "unknown variable '${" + name + "}' (variables: " + join(known) + ")"});
      return nullptr;
    }
    if (it->is_null()) {
      errors_.push_back({path, "variable '${" + name + "}' has no value; give it one with --set " + name + "=VALUE"});
      return nullptr;
    }
    return &*it;
  }
  const json& vars_;
  std::vector<GraphError>& errors_;
  std::set<std::string> referenced_;
};

std::string expected_text(const ParamSpec& p) {
  switch (p.type) {
    case ParamType::Bool: return "expected boolean";
    case ParamType::String: return "expected string";
    case ParamType::Json: return "expected JSON";
    case ParamType::Enum: {
      std::vector<std::string> q;
      for (const auto& c : p.choices) q.push_back("\"" + c + "\"");
      return "expected one of " + join(q);
    }
    case ParamType::Int:
    case ParamType::Float: {
      std::string t = p.type == ParamType::Int ? "expected integer" : "expected number";
      if (p.min && p.max) return t + " in [" + fmt_num(*p.min) + ", " + fmt_num(*p.max) + "]";
      if (p.min) return t + " >= " + fmt_num(*p.min);
      if (p.max) return t + " <= " + fmt_num(*p.max);
      return t;
    }
  }
  return "expected ?";
}

// Returns the canonical value, or nullopt (and an error) when the value does not fit the spec.
std::optional<json> check_param(const ParamSpec& p, json v, const json& raw, const std::string& path,
                                std::vector<GraphError>& errors) {
  auto fail = [&] {
    errors.push_back({path, expected_text(p) + ", got " + show(v)});
    return std::nullopt;
  };
  // A whole-string ${var} whose value is a number, used for a string parameter: keep it as text.
  if ((p.type == ParamType::String || p.type == ParamType::Enum) && raw.is_string() && !v.is_string() &&
      (v.is_number() || v.is_boolean()))
    v = v.dump();
  switch (p.type) {
    case ParamType::Bool:
      if (!v.is_boolean()) return fail();
      return v;
    case ParamType::String:
      if (!v.is_string()) return fail();
      return v;
    case ParamType::Json: return v;
    case ParamType::Enum:
      if (!v.is_string() || std::find(p.choices.begin(), p.choices.end(), v.get<std::string>()) == p.choices.end())
        return fail();
      return v;
    case ParamType::Int: {
      if (!v.is_number()) return fail();
      double d = v.get<double>();
      if (!v.is_number_integer() && std::floor(d) != d) return fail();
      if ((p.min && d < *p.min) || (p.max && d > *p.max)) return fail();
      return v.is_number_integer() ? v : json(static_cast<int64_t>(d));
    }
    case ParamType::Float: {
      if (!v.is_number()) return fail();
      double d = v.get<double>();
      if (!std::isfinite(d) || (p.min && d < *p.min) || (p.max && d > *p.max)) return fail();
      return json(d);  // 1 and 1.0 are one cache key
    }
  }
  return fail();
}

std::optional<PortRef> parse_ref(const json& v, const std::string& path, std::vector<GraphError>& errors) {
  if (v.is_string()) {
    auto s = v.get<std::string>();
    auto dot = s.find('.');
    if (dot != std::string::npos && dot > 0 && dot + 1 < s.size()) return PortRef{s.substr(0, dot), s.substr(dot + 1)};
  }
  errors.push_back({path, "expected \"node.port\", got " + show(v)});
  return std::nullopt;
}

bool types_match(const std::string& produced, const std::string& expected) {
  return produced == expected || produced == "Any" || expected == "Any";
}

void check_keys(const json& obj, const std::vector<std::string>& allowed, const std::string& path,
                std::vector<GraphError>& errors) {
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
      errors.push_back({path.empty() ? it.key() : path + "." + it.key(), "unknown key (allowed: " + join(allowed) + ")"});
}

}  // namespace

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

Override Override::parse(std::string_view kv) {
  auto eq = kv.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw std::invalid_argument("expected key=value, got '" + std::string(kv) + "'");
  Override o;
  o.key = std::string(kv.substr(0, eq));
  std::string text(kv.substr(eq + 1));
  json parsed = json::parse(text, nullptr, /*allow_exceptions=*/false);
  o.value = parsed.is_discarded() ? json(text) : parsed;
  return o;
}

bool is_pattern_key(std::string_view key) {
  auto dot = key.find('.');
  return dot != std::string_view::npos && key.substr(0, dot).find('*') != std::string_view::npos;
}

bool glob_match(std::string_view pattern, std::string_view text) {
  // Greedy with one backtrack point (the last '*'): linear enough for node ids.
  size_t p = 0, t = 0, star = std::string_view::npos, resume = 0;
  while (t < text.size()) {
    if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      resume = t;
    } else if (p < pattern.size() && pattern[p] == text[t]) {
      ++p, ++t;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      t = ++resume;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

namespace {
json with_set_dir(const json& v, const std::string& dir) {
  if (v.is_string()) {
    std::string s = v.get<std::string>();
    for (size_t p; (p = s.find("${set_dir}")) != std::string::npos;) s.replace(p, 10, dir);
    return s;
  }
  if (v.is_array() || v.is_object()) {
    json out = v;
    for (auto it = out.begin(); it != out.end(); ++it) *it = with_set_dir(*it, dir);
    return out;
  }
  return v;
}
}  // namespace

std::vector<Override> set_file_overrides(const json& doc, const std::filesystem::path& file) {
  const std::string name = "set file " + file.string();
  if (!doc.is_object())
    throw std::runtime_error(name + ": expected a JSON object of overrides {\"node.param\": value, \"variable\": value}, got " +
                             show(doc));
  const std::string dir = std::filesystem::absolute(file).parent_path().lexically_normal().string();
  std::vector<Override> out;
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    if (it.key() == "doc") {
      if (!it.value().is_string()) throw std::runtime_error(name + ": \"doc\": expected a string, got " + show(it.value()));
      continue;
    }
    if (it.key().empty() || it.key().front() == '.' || it.key().back() == '.')
      throw std::runtime_error(name + ": key '" + it.key() + "': expected \"node.param\" or \"variable\"");
    out.push_back({it.key(), with_set_dir(it.value(), dir), name});
  }
  // An object has no order: patterns first, so that an exact key of the same file wins.
  std::stable_partition(out.begin(), out.end(), [](const Override& o) { return is_pattern_key(o.key); });
  return out;
}

std::vector<Override> read_set_file(const std::filesystem::path& file) {
  json doc;
  try {
    doc = read_json_file(file);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("set file ") + e.what());
  }
  return set_file_overrides(doc, file);
}

json read_json_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return json::parse(ss.str());
  } catch (const json::parse_error& e) {
    throw std::runtime_error(file.string() + ": invalid JSON: " + e.what());
  }
}

namespace {

// Whether expand_includes has anything to do: without includes the document is built as it is
// (no copy: building a 1000-node graph is benchmarked, bench/engine).
bool has_includes(const json& doc) {
  if (!doc.is_object() || doc.contains("inputs")) return doc.is_object();
  if (!doc.contains("nodes") || !doc["nodes"].is_array()) return false;
  return std::any_of(doc["nodes"].begin(), doc["nodes"].end(), [](const json& n) { return n.is_object() && n.contains("graph"); });
}

// The graph of a document without includes, built by the phases after expansion (parse,
// override, resolve, wire, order; below); `expanded` says where its nodes came from (empty for a
// document that had none).
Graph build_flat(const json& doc, const ExpandedGraph& expanded, const Registry& registry,
                 const std::vector<Override>& overrides, const std::filesystem::path& graph_dir,
                 std::vector<GraphError>& errors);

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

namespace {

// The phases of build_flat, in pipeline order: parse, override, resolve, wire, order (the
// includes are expanded before, by build_graph). Each phase appends its errors and goes on, so
// that one pass reports every problem.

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

// parse: one node object of the document, appended to `p` unless it has no usable id.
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

// parse: the document's keys, "seed", "vars" and "nodes" (with `expanded` saying where each
// node came from, for messages); takes a JSON object, returns the nodes unresolved.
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

// override: the graph's variables — the file's defaults, the built-in ${graph_dir}, then the
// overrides without a dot, in order (a later one wins).
json graph_variables(const json& declared, const std::filesystem::path& graph_dir, const std::vector<Override>& overrides) {
  json vars = declared;
  vars["graph_dir"] = graph_dir.empty() ? std::string(".") : graph_dir.string();
  for (const auto& o : overrides)
    if (o.key.find('.') == std::string::npos) vars[o.key] = o.value;
  return vars;
}

// override: one parameter of one node set by `where` ("--set fit.epochs").
void set_param(RawNode& raw, const std::string& param, const json& value, const std::string& where) {
  raw.raw_params[param] = value;
  raw.override_paths[param] = where;
  raw.text_params.erase(param);
}

// override: the parameter overrides (--set node.param=value, set files), in order (a later one
// wins), written into the nodes' raw params. They change the params before anything is hashed,
// so a node's cache key moves only when one of its own parameters does, whether the override
// named it or a pattern matched it.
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

// resolve: one node's parameters — substituted, type-checked against its schema, and every
// parameter not given filled with its default; returns the canonical params object.
json resolve_node_params(const GraphNode& node, const RawNode& raw, Substituter& subst, std::vector<GraphError>& errors) {
  const NodeSchema& schema = node.def->schema;
  json params = json::object();
  for (auto it = raw.raw_params.begin(); it != raw.raw_params.end(); ++it) {
    auto op = raw.override_paths.find(it.key());
    std::string path = op != raw.override_paths.end() ? op->second : node.path + ".params." + it.key();
    const ParamSpec* spec = schema.find_param(it.key());
    if (!spec) {
      std::vector<std::string> known;
      for (const auto& p : schema.params) known.push_back(p.name);
      errors.push_back({path, "unknown parameter of " + schema.id + " (parameters: " + join(known) + ")"});
      continue;
    }
    json v = subst.apply(it.value(), path);
    // An included graph's "${var}" was substituted by the expansion: it was written as a string.
    const json raw_text = raw.text_params.count(it.key()) ? json("${}") : it.value();
    if (auto c = check_param(*spec, v, raw_text, path, errors)) params[spec->name] = *c;
  }
  for (const auto& spec : schema.params) {
    if (params.contains(spec.name) || raw.raw_params.contains(spec.name)) continue;
    if (spec.default_value.is_null()) {
      if (spec.type == ParamType::Json) {
        params[spec.name] = nullptr;  // a JSON parameter may legitimately default to null
        continue;
      }
      errors.push_back({node.path + ".params." + spec.name,
                        "missing required parameter (" + expected_text(spec).substr(9) +
                            (spec.doc.empty() ? "" : ": " + spec.doc) + ")"});
      continue;
    }
    params[spec.name] = spec.type == ParamType::Float ? json(spec.default_value.get<double>()) : spec.default_value;
  }
  return params;
}

// resolve: every node's seed (its own, else derived from the graph seed) and params (nodes of an
// unknown type keep none).
void resolve_params(ParsedGraph& p, Substituter& subst, std::vector<GraphError>& errors) {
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
    std::vector<std::string> known;
    for (const auto& port : src.def->schema.outputs) known.push_back(port.name);
    errors.push_back({path, "node '" + ref.node + "' (" + src.type + ") has no output '" + ref.port +
                                "' (outputs: " + join(known) + ")"});
  }
  return out;
}

// wire: each node's inputs (GraphNode::inputs) after ${var} substitution, checked against the
// ports and types at both ends, and every required input present.
void wire_inputs(ParsedGraph& p, Substituter& subst, std::vector<GraphError>& errors) {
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
        std::vector<std::string> known;
        for (const auto& port : node.def->schema.inputs) known.push_back(port.name);
        errors.push_back({path, "unknown input port of " + node.type + " (inputs: " + join(known) + ")"});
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

// wire: the document's "outputs" (name -> port, file order), each checked to name an output port.
std::vector<std::pair<std::string, PortRef>> wire_outputs(const json& doc, const ParsedGraph& p, Substituter& subst,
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

// Variables given on the command line that nothing declares or uses are typos. Known only once
// every ${var} has been substituted (`referenced`).
void check_variable_overrides(const std::vector<Override>& overrides, const json& declared,
                              const std::set<std::string>& referenced, std::vector<GraphError>& errors) {
  for (const auto& o : overrides)
    if (o.key.find('.') == std::string::npos && !declared.contains(o.key) && !referenced.count(o.key)) {
      std::vector<std::string> known;
      for (auto k = declared.begin(); k != declared.end(); ++k) known.push_back(k.key());
      errors.push_back({o.where(), "unknown variable (variables: " + join(known) + ")"});
    }
}

// order: one cycle among the nodes not `done` by the topological sort, "a -> b -> a" in
// producer -> consumer reading order. Walks producer links from the first such node until one
// repeats: that loop is a cycle.
std::string describe_cycle(const std::vector<GraphNode>& nodes, const std::map<std::string, size_t>& by_id,
                           const std::vector<bool>& done) {
  const size_t n = nodes.size();
  size_t start = 0;
  while (done[start]) ++start;
  std::vector<size_t> walk;
  std::vector<int> pos(n, -1);
  size_t cur = start;
  while (pos[cur] < 0) {
    pos[cur] = static_cast<int>(walk.size());
    walk.push_back(cur);
    size_t next = cur;
    for (const auto& [port, ref] : nodes[cur].inputs)
      if (auto it = by_id.find(ref.node); it != by_id.end() && !done[it->second]) {
        next = it->second;
        break;
      }
    cur = next;
  }
  std::vector<std::string> names;
  for (size_t k = static_cast<size_t>(pos[cur]); k < walk.size(); ++k) names.push_back(nodes[walk[k]].id);
  std::reverse(names.begin(), names.end());
  names.push_back(names.front());
  return join(names, " -> ");
}

// order: the nodes' indices, producers first (Kahn). Among the ready nodes the smallest file
// index goes first: a stable order that keeps the file's order where it can. Nodes on or behind
// a cycle follow in file order, and one cycle is reported by name.
std::vector<size_t> topological_order(const std::vector<GraphNode>& nodes, const std::map<std::string, size_t>& by_id,
                                      std::vector<GraphError>& errors) {
  const size_t n = nodes.size();
  std::vector<std::vector<size_t>> consumers(n);
  std::vector<size_t> indegree(n, 0);
  for (size_t i = 0; i < n; ++i) {
    std::set<size_t> producers;
    for (const auto& [port, ref] : nodes[i].inputs)
      if (auto it = by_id.find(ref.node); it != by_id.end()) producers.insert(it->second);
    for (size_t p : producers) {
      consumers[p].push_back(i);
      ++indegree[i];
    }
  }
  std::vector<size_t> order, ready;
  for (size_t i = 0; i < n; ++i)
    if (indegree[i] == 0) ready.push_back(i);
  while (!ready.empty()) {
    auto mn = std::min_element(ready.begin(), ready.end());
    size_t i = *mn;
    ready.erase(mn);
    order.push_back(i);
    for (size_t c : consumers[i])
      if (--indegree[c] == 0) ready.push_back(c);
  }
  if (order.size() != n) {
    std::vector<bool> done(n, false);
    for (size_t i : order) done[i] = true;
    errors.push_back({"nodes", "cycle: " + describe_cycle(nodes, by_id, done)});
    for (size_t i = 0; i < n; ++i)
      if (!done[i]) order.push_back(i);
  }
  return order;
}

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
  Substituter subst(g.vars, errors);
  resolve_params(p, subst, errors);
  wire_inputs(p, subst, errors);
  g.outputs = wire_outputs(doc, p, subst, errors);
  check_variable_overrides(overrides, p.declared, subst.referenced(), errors);
  for (size_t i : topological_order(p.nodes, p.by_id, errors)) g.nodes.push_back(std::move(p.nodes[i]));
  return g;
}

}  // namespace

json validate_params(const NodeSchema& schema, const json& given) {
  std::vector<GraphError> errors;
  json params = json::object();
  if (!given.is_null() && !given.is_object()) errors.push_back({"params", "expected an object, got " + show(given)});
  if (given.is_object())
    for (auto it = given.begin(); it != given.end(); ++it) {
      const ParamSpec* spec = schema.find_param(it.key());
      if (!spec) {
        errors.push_back({"params." + it.key(), "unknown parameter of " + schema.id});
        continue;
      }
      if (auto c = check_param(*spec, it.value(), it.value(), "params." + it.key(), errors)) params[spec->name] = *c;
    }
  for (const auto& spec : schema.params) {
    if (given.is_object() && given.contains(spec.name)) continue;
    if (spec.default_value.is_null() && spec.type != ParamType::Json)
      errors.push_back({"params." + spec.name, "missing required parameter"});
    else
      params[spec.name] = spec.type == ParamType::Float ? json(spec.default_value.get<double>()) : spec.default_value;
  }
  if (!errors.empty()) throw GraphValidationError(std::move(errors));
  return params;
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
