// Graphs that include graphs (docs/graph-format.md, "Including graphs"). An include node is
// replaced by the included file's nodes before the graph is built, so everything after this file
// (parameter checks, `--set`, seeds, cache keys, sweeps' swaps) sees ordinary nodes: the expanded
// graph is the graph one would have written by hand, and has its cache keys.
#include <algorithm>
#include <optional>
#include <set>

#include "error_text.h"
#include "iif/graph.h"
#include "node_id.h"
#include "substitute.h"

namespace iif {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// The ${name} of an included graph, replaced by the value its including node gave (or the
// included graph's default). Those values are JSON written in the including graph and may hold
// that graph's own ${...}: they are left in place for it to substitute, exactly as if the value
// had been written there. Same rules as a graph's variables: a whole-string "${x}" becomes the
// value, inside a longer string the value is spliced in as text.
class PartVars {
 public:
  PartVars(const json& values, std::string file, std::vector<GraphError>& errors)
      : values_(values), file_(std::move(file)), errors_(errors) {}

  json apply(const json& v, const std::string& path) const {
    return substitute_variables(v, path, [this](const std::string& name, const std::string& p) { return lookup(name, p); },
                                errors_);
  }

 private:
  const json* lookup(const std::string& name, const std::string& path) const {
    auto it = values_.find(name);
    if (it == values_.end()) {
      errors_.push_back({path, "unknown variable '${" + name + "}' of " + file_ + " (variables: " + join(keys_of(values_)) + ")"});
      return nullptr;
    }
    if (it->is_null()) {
      errors_.push_back({path, "variable '${" + name + "}' of " + file_ + " has no value; the including node gives it: \"params\": {\"" +
                                   name + "\": VALUE}"});
      return nullptr;
    }
    return &*it;
  }
  const json& values_;
  std::string file_;
  std::vector<GraphError>& errors_;
};

// One include node of a graph, expanded.
struct Include {
  std::string file;                            // as written in "graph"
  std::map<std::string, std::string> outputs;  // output name -> wire, in the including graph's ids
  std::map<std::string, std::string> unbound;  // output name -> why it has no wire
  std::vector<std::string> node_ids;
};

// One graph document, expanded: its nodes (with its includes' nodes in their place) under the
// ids it sees; a wire "node.port" names one of them, a bare "name" one of its declared inputs.
struct Level {
  std::vector<json> nodes;
  std::vector<ExpandedGraph::Origin> origins;
  json outputs = json::object();
  std::map<std::string, Include> includes;  // include id -> what it expanded to
};

class Expander {
 public:
  explicit Expander(std::vector<GraphError>& errors) : errors_(errors) {}

  // `where` prefixes JSON paths ("" at the top, "nodes[6] -> parts/pass.json: " inside);
  // `vars` is the included graph's variable values, null at the top (whose ${...} build_graph
  // substitutes, with --set applied).
  Level expand(const json& doc, const fs::path& dir, const std::string& where, const json* vars, const std::string& file) {
    Level level;
    std::optional<PartVars> subst;
    if (vars) subst.emplace(*vars, file, errors_);
    const json& nodes = doc["nodes"];
    for (size_t i = 0; i < nodes.size(); ++i) {
      const std::string path = where + "nodes[" + std::to_string(i) + "]";
      json n = nodes[i];
      if (n.is_object() && n.contains("graph")) {
        if (subst) {  // what this graph hands to the included one is written in this graph's variables
          if (n.contains("params")) n["params"] = subst->apply(n["params"], path + ".params");
          if (n.contains("inputs")) n["inputs"] = subst->apply(n["inputs"], path + ".inputs");
        }
        include(n, path, dir, level);
        continue;
      }
      ExpandedGraph::Origin origin;
      origin.path = path;
      if (subst && n.is_object()) {
        if (n.contains("params") && n["params"].is_object())
          for (auto it = n["params"].begin(); it != n["params"].end(); ++it) {
            json v = subst->apply(it.value(), path + ".params." + it.key());
            if (it.value().is_string() && is_whole_reference(it.value().get<std::string>()) && (v.is_number() || v.is_boolean())) origin.text_params.push_back(it.key());
            it.value() = std::move(v);
          }
        if (n.contains("inputs")) n["inputs"] = subst->apply(n["inputs"], path + ".inputs");
      }
      level.nodes.push_back(std::move(n));
      level.origins.push_back(std::move(origin));
    }
    if (doc.contains("outputs"))
      level.outputs = subst ? subst->apply(doc["outputs"], where + "outputs") : doc["outputs"];

    // An include's id names its outputs ("crf.camera_response"): it may not also be a node's.
    for (const auto& [id, inc] : level.includes)
      for (size_t k = 0; k < level.nodes.size(); ++k)
        if (level.nodes[k].is_object() && level.nodes[k].value("id", "") == id)
          errors_.push_back({level.origins[k].path + ".id", "duplicate id '" + id + "' (also an include of " + inc.file + ")"});
    resolve(level);
    return level;
  }

 private:
  // Wires "inc.output" through an include of this graph become the wire that output names.
  void resolve(Level& level) {
    auto through = [&](std::string w, const std::string& path) {
      for (int hop = 0; hop < 64; ++hop) {
        auto dot = w.find('.');
        if (w.find("${") != std::string::npos || dot == std::string::npos) return w;
        auto inc = level.includes.find(w.substr(0, dot));
        if (inc == level.includes.end()) return w;
        const std::string port = w.substr(dot + 1);
        if (auto u = inc->second.unbound.find(port); u != inc->second.unbound.end()) {
          errors_.push_back({path, "'" + inc->first + "." + port + "': " + u->second});
          return w;
        }
        auto out = inc->second.outputs.find(port);
        if (out == inc->second.outputs.end()) {
          std::vector<std::string> known;
          for (const auto& [name, wire] : inc->second.outputs) known.push_back(name);
          errors_.push_back({path, "'" + inc->first + "' (" + inc->second.file + ") has no output '" + port +
                                       "' (outputs: " + join(known) + ")"});
          return w;
        }
        w = out->second;
      }
      errors_.push_back({path, "the outputs of includes are wired in a loop: " + w});
      return w;
    };
    for (size_t k = 0; k < level.nodes.size(); ++k) {
      json& n = level.nodes[k];
      if (!n.is_object() || !n.contains("inputs") || !n["inputs"].is_object()) continue;
      const auto& paths = level.origins[k].input_paths;
      for (auto it = n["inputs"].begin(); it != n["inputs"].end(); ++it) {
        if (!it.value().is_string()) continue;
        auto p = paths.find(it.key());
        it.value() = through(it.value().get<std::string>(), p != paths.end() ? p->second : level.origins[k].path + ".inputs." + it.key());
      }
    }
    if (level.outputs.is_object())
      for (auto it = level.outputs.begin(); it != level.outputs.end(); ++it)
        if (it.value().is_string()) it.value() = through(it.value().get<std::string>(), "outputs." + it.key());
  }

  // Reads an included graph; nullopt (and an error) when it cannot be used.
  std::optional<json> read_part(const fs::path& file, const std::string& label, const std::string& path) {
    json part;
    try {
      part = read_json_file(file);
    } catch (const std::exception& e) {
      errors_.push_back({path + ".graph", e.what()});
      return std::nullopt;
    }
    const std::string where = path + " -> " + label + ": ";
    if (!part.is_object() || !part.contains("nodes") || !part["nodes"].is_array()) {
      errors_.push_back({path + ".graph", label + ": an included graph is a JSON object with \"nodes\" (an array)"});
      return std::nullopt;
    }
    bool ok = true;
    for (auto it = part.begin(); it != part.end(); ++it) {
      if (it.key() == "seed") {
        errors_.push_back({where + "seed", "an included graph has no seed of its own: its nodes' seeds derive from the "
                                           "including graph's seed and their expanded ids"});
        ok = false;
      } else if (!std::set<std::string>{"doc", "description", "vars", "inputs", "nodes", "outputs"}.count(it.key())) {
        errors_.push_back({where + it.key(), "unknown key (allowed: doc, description, vars, inputs, nodes, outputs)"});
        ok = false;
      }
    }
    for (const char* key : {"vars", "inputs", "outputs"})
      if (part.contains(key) && !part[key].is_object()) {
        errors_.push_back({where + key, std::string("expected an object, got ") + show(part[key])});
        ok = false;
      }
    if (part.contains("inputs"))
      for (auto it = part["inputs"].begin(); it != part["inputs"].end(); ++it) {
        const json& d = it.value();
        bool good = d.is_string() || d.is_object();
        if (d.is_object())
          for (auto f = d.begin(); f != d.end(); ++f)
            if (!((f.key() == "optional" && f.value().is_boolean()) || (f.key() == "doc" && f.value().is_string()))) good = false;
        if (!good) {
          errors_.push_back({where + "inputs." + it.key(),
                             "expected {\"optional\"?: bool, \"doc\"?: string} or a doc string, got " + show(d)});
          ok = false;
        }
      }
    if (!ok) return std::nullopt;
    return part;
  }

  void include(const json& n, const std::string& path, const fs::path& dir, Level& level) {
    for (auto it = n.begin(); it != n.end(); ++it)
      if (!std::set<std::string>{"id", "graph", "prefix", "params", "inputs", "doc"}.count(it.key()))
        errors_.push_back({path + "." + it.key(), "unknown key of an include (allowed: id, graph, prefix, params, inputs, doc)"});
    if (!n.contains("id") || !n["id"].is_string() || !is_valid_node_id(n["id"].get<std::string>())) {
      errors_.push_back({path + ".id", "expected an id of letters, digits, '_' or '-', got " +
                                          (n.contains("id") ? show(n["id"]) : std::string("nothing"))});
      return;
    }
    const std::string id = n["id"].get<std::string>();
    if (level.includes.count(id)) {
      errors_.push_back({path + ".id", "duplicate id '" + id + "' (another include of this graph)"});
      return;
    }
    if (!n["graph"].is_string() || n["graph"].get<std::string>().empty()) {
      errors_.push_back({path + ".graph", "expected the path of a graph file, relative to this graph's folder, got " + show(n["graph"])});
      return;
    }
    std::string prefix = id + "_";
    if (n.contains("prefix")) {
      if (!n["prefix"].is_string() || !has_only_id_chars(n["prefix"].get<std::string>())) {
        errors_.push_back({path + ".prefix", "expected a string of letters, digits, '_' or '-' (may be empty), got " + show(n["prefix"])});
        return;
      }
      prefix = n["prefix"].get<std::string>();
    }
    const json params = n.value("params", json::object()), inputs = n.value("inputs", json::object());
    if (!params.is_object()) errors_.push_back({path + ".params", "expected an object, got " + show(params)});
    if (!inputs.is_object()) errors_.push_back({path + ".inputs", "expected an object {\"input\": \"node.port\"}, got " + show(inputs)});
    if (!params.is_object() || !inputs.is_object()) return;

    const std::string label = n["graph"].get<std::string>();
    const fs::path file = (dir / label).lexically_normal();
    std::error_code ec;
    fs::path canonical = fs::weakly_canonical(file, ec);
    if (ec) canonical = fs::absolute(file);
    if (auto on = std::find(stack_.begin(), stack_.end(), canonical); on != stack_.end()) {
      std::string chain;
      for (auto s = on; s != stack_.end(); ++s) chain += labels_[s - stack_.begin()] + " -> ";
      errors_.push_back({path + ".graph", "include cycle: " + chain + label});
      return;
    }
    std::optional<json> part = read_part(file, label, path);
    if (!part) return;
    const json declared_vars = part->value("vars", json::object());
    const json declared_inputs = part->value("inputs", json::object());

    // The include's params: a name without a dot sets a variable of the included graph, a
    // "node.param" (or "pattern*.param") key a parameter of its nodes, as --set does.
    json vars = declared_vars;
    vars["graph_dir"] = fs::absolute(file).parent_path().string();
    std::vector<std::pair<std::string, const json*>> node_params;
    for (auto it = params.begin(); it != params.end(); ++it) {
      if (it.key().find('.') != std::string::npos)
        node_params.emplace_back(it.key(), &it.value());
      else if (declared_vars.contains(it.key()))
        vars[it.key()] = it.value();
      else
        errors_.push_back({path + ".params." + it.key(), label + " has no variable '" + it.key() + "' (variables: " +
                                                            join(keys_of(declared_vars)) + "; a node's parameter is \"node.param\")"});
    }
    for (auto it = inputs.begin(); it != inputs.end(); ++it) {
      if (!declared_inputs.contains(it.key()))
        errors_.push_back({path + ".inputs." + it.key(), label + " has no input '" + it.key() + "' (inputs: " +
                                                            join(keys_of(declared_inputs)) + ")"});
      else if (!it.value().is_string())
        errors_.push_back({path + ".inputs." + it.key(), "expected \"node.port\", got " + show(it.value())});
    }
    auto optional = [&](const std::string& name) {
      const json& d = declared_inputs[name];
      return d.is_object() && d.value("optional", false);
    };
    for (auto it = declared_inputs.begin(); it != declared_inputs.end(); ++it)
      if (!inputs.contains(it.key()) && !optional(it.key())) {
        const json& d = it.value();
        std::string doc = d.is_string() ? d.get<std::string>() : d.is_object() ? d.value("doc", "") : "";
        errors_.push_back({path + ".inputs." + it.key(), "missing input of " + label + (doc.empty() ? "" : " (" + doc + ")")});
      }

    stack_.push_back(canonical);
    labels_.push_back(label);
    Level inner = expand(*part, fs::absolute(file).parent_path(), path + " -> " + label + ": ", &vars, label);
    stack_.pop_back();
    labels_.pop_back();

    for (const auto& [key, value] : node_params) {
      const std::string node = key.substr(0, key.find('.')), param = key.substr(key.find('.') + 1);
      size_t matched = 0;
      for (size_t k = 0; k < inner.nodes.size(); ++k) {
        json& in = inner.nodes[k];
        if (!in.is_object() || !in.contains("id") || !in["id"].is_string()) continue;
        const std::string inner_id = in["id"].get<std::string>();
        if (node.find('*') != std::string::npos ? !glob_match(node, inner_id) : inner_id != node) continue;
        if (!in.contains("params") || !in["params"].is_object()) in["params"] = json::object();
        in["params"][param] = *value;
        auto& origin = inner.origins[k];
        origin.param_paths[param] = path + ".params." + key;
        std::erase(origin.text_params, param);
        ++matched;
      }
      if (matched == 0) {
        std::vector<std::string> ids;
        for (const auto& in : inner.nodes)
          if (in.is_object() && in.contains("id") && in["id"].is_string()) ids.push_back(in["id"].get<std::string>());
        errors_.push_back({path + ".params." + key, (node.find('*') != std::string::npos ? "the pattern '" + node + "' matches no node"
                                                                                           : "no node '" + node + "'") +
                                                         " of " + label + " (nodes: " + join(ids) + ")"});
      }
    }

    // Into this graph's ids: the prefix on every node, a bare input name replaced by the wire
    // the include gives it (an optional input left unconnected drops the wire).
    auto wire_here = [&](const std::string& w, const std::string& at, bool& drop, std::string* bound_at = nullptr) -> std::string {
      drop = false;
      if (w.find("${") != std::string::npos) {
        errors_.push_back({at, "a wire of an included graph cannot depend on the including graph's variables: " + show(w)});
        return w;
      }
      if (w.find('.') != std::string::npos) return prefix + w;
      if (inputs.contains(w) && inputs[w].is_string()) {
        if (bound_at) *bound_at = path + ".inputs." + w;
        return inputs[w].get<std::string>();
      }
      drop = true;
      if (!declared_inputs.contains(w))
        errors_.push_back({at, label + " declares no input '" + w + "' (inputs: " + join(keys_of(declared_inputs)) +
                                   "; a node's output is \"node.port\")"});
      return w;
    };
    Include inc;
    inc.file = label;
    for (size_t k = 0; k < inner.nodes.size(); ++k) {
      json& in = inner.nodes[k];
      if (in.is_object() && in.contains("id") && in["id"].is_string()) {
        in["id"] = prefix + in["id"].get<std::string>();
        inc.node_ids.push_back(in["id"].get<std::string>());
      }
      if (in.is_object() && in.contains("inputs") && in["inputs"].is_object()) {
        json wired = json::object();
        for (auto it = in["inputs"].begin(); it != in["inputs"].end(); ++it) {
          if (!it.value().is_string()) {
            wired[it.key()] = it.value();
            continue;
          }
          bool drop = false;
          std::string bound_at;
          std::string w = wire_here(it.value().get<std::string>(), inner.origins[k].path + ".inputs." + it.key(), drop, &bound_at);
          if (!drop) wired[it.key()] = w;
          if (!bound_at.empty()) inner.origins[k].input_paths[it.key()] = bound_at;  // the outermost include that wired it
        }
        in["inputs"] = std::move(wired);
      }
      level.nodes.push_back(std::move(in));
      level.origins.push_back(std::move(inner.origins[k]));
    }
    if (inner.outputs.is_object())
      for (auto it = inner.outputs.begin(); it != inner.outputs.end(); ++it) {
        if (!it.value().is_string()) {
          errors_.push_back({path + " -> " + label + ": outputs." + it.key(), "expected \"node.port\", got " + show(it.value())});
          continue;
        }
        bool drop = false;
        std::string w = wire_here(it.value().get<std::string>(), path + " -> " + label + ": outputs." + it.key(), drop);
        if (drop)
          inc.unbound[it.key()] = "output of " + label + " that passes on its input '" + it.value().get<std::string>() +
                                  "', which this include leaves unconnected";
        else
          inc.outputs[it.key()] = w;
      }
    level.includes[id] = std::move(inc);
  }

  std::vector<GraphError>& errors_;
  std::vector<fs::path> stack_;     // the included files being expanded, outermost first
  std::vector<std::string> labels_;  // and their names as written, for the cycle message
};

}  // namespace

ExpandedGraph expand_includes(const json& doc, const fs::path& graph_dir, std::vector<GraphError>& errors) {
  ExpandedGraph out;
  out.doc = doc;
  if (!doc.is_object() || !doc.contains("nodes") || !doc["nodes"].is_array()) return out;  // build_graph reports the shape
  if (doc.contains("inputs")) {
    errors.push_back({"inputs", "only an included graph has inputs (its including node wires them): run a graph that includes this one"});
    out.doc.erase("inputs");
  }
  Expander expander(errors);
  Level top = expander.expand(doc, graph_dir.empty() ? fs::path(".") : graph_dir, "", nullptr, "");
  out.doc["nodes"] = json(top.nodes);
  if (doc.contains("outputs")) out.doc["outputs"] = top.outputs;
  out.origins = std::move(top.origins);
  for (auto& [id, inc] : top.includes) out.includes[id] = std::move(inc.node_ids);
  return out;
}

}  // namespace iif
