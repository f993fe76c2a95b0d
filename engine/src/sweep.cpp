// Sweeps (see sweep.h): expansion into variants, validation of all of them before anything runs,
// execution against one cache, and the results table.
#include "iif/sweep.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "iif/report.h"
#include "substitute.h"

namespace iif {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

std::string swap_label(const json& swap) {
  if (swap.contains("name") && swap["name"].is_string()) return swap["name"].get<std::string>();
  if (swap.contains("type") && swap["type"].is_string()) return swap["type"].get<std::string>();
  return swap.dump();
}

void check_swap(const json& swap, const std::string& path, std::vector<GraphError>& errors) {
  if (!swap.is_object()) {
    errors.push_back({path, "expected a swap {\"type\", \"params\"?, \"inputs\"?, \"name\"?}, got " + swap.dump()});
    return;
  }
  for (auto it = swap.begin(); it != swap.end(); ++it)
    if (it.key() != "type" && it.key() != "params" && it.key() != "inputs" && it.key() != "name")
      errors.push_back({path + "." + it.key(), "unknown key (allowed: type, params, inputs, name)"});
  if (!swap.contains("type") || !swap["type"].is_string()) errors.push_back({path + ".type", "expected a node type id"});
  if (swap.contains("params") && !swap["params"].is_object()) errors.push_back({path + ".params", "expected an object"});
  if (swap.contains("inputs") && !swap["inputs"].is_object()) errors.push_back({path + ".inputs", "expected an object"});
}

// "set_files": ["../sets/demo.json", ...], paths relative to the sweep file's folder; problems
// are collected under `path` ("set_files[0]", "variants[2].set_files[0]").
std::vector<Override> set_files_of(const json& list, const std::string& dir, const std::string& path,
                                   std::vector<GraphError>& errors) {
  std::vector<Override> out;
  if (!list.is_array()) {
    errors.push_back({path, "expected an array of set file paths, relative to the sweep file"});
    return out;
  }
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string at = path + "[" + std::to_string(i) + "]";
    if (!list[i].is_string()) {
      errors.push_back({at, "expected the path of a set file, got " + list[i].dump()});
      continue;
    }
    try {
      for (auto& o : read_set_file((fs::path(dir) / list[i].get<std::string>()).lexically_normal()))
        out.push_back(std::move(o));
    } catch (const std::exception& e) {
      errors.push_back({at, e.what()});
    }
  }
  return out;
}

std::vector<Override> overrides_of(const json& set, const std::string& dir) {
  std::vector<Override> o;
  for (auto it = set.begin(); it != set.end(); ++it) o.push_back({it.key(), replace_in_strings(it.value(), "${sweep_dir}", dir), {}});
  // An object has no order: patterns first, so that an exact key of the same "set" wins.
  std::stable_partition(o.begin(), o.end(), [](const Override& x) { return is_pattern_key(x.key); });
  return o;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string file_safe(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' || c == '=') ? c : '_';
  return out.substr(0, 100);
}

struct Columns {
  std::vector<std::string> overrides, nodes, metrics;
};
Columns columns_of(const std::vector<SweepRow>& rows) {
  Columns c;
  std::set<std::string> o, n, m;
  for (const auto& r : rows) {
    for (auto it = r.overrides.begin(); it != r.overrides.end(); ++it)
      if (o.insert(it.key()).second) c.overrides.push_back(it.key());
    for (const auto& rec : r.result.nodes)
      if (n.insert(rec.id).second) c.nodes.push_back(rec.id);
    for (const auto& [name, v] : r.result.metrics) m.insert(name);
  }
  c.metrics.assign(m.begin(), m.end());
  return c;
}

double compute_seconds(const RunResult& r) {
  double s = 0;
  for (const auto& n : r.nodes) s += n.compute_seconds;
  return s;
}

const char* status_name(const SweepRow& row) {
  if (!row.missing.empty()) return "missing";
  const RunResult& r = row.result;
  return r.status == RunResult::Status::Ok ? "ok" : r.status == RunResult::Status::Failed ? "failed" : "cancelled";
}

// The phases of parse_sweep, in order. Each appends its errors and goes on, so that one pass
// reports every problem of the sweep file.

// parse: the sweep's own keys.
void check_sweep_keys(const json& doc, std::vector<GraphError>& errors) {
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (!std::set<std::string>{"base", "set_files", "set", "grid", "swaps", "variants", "outputs", "doc", "description"}.count(it.key()))
      errors.push_back({it.key(), "unknown key (allowed: base, set_files, set, grid, swaps, variants, outputs, doc)"});
}

// parse: "base", the base graph's file (relative to `dir`, the sweep's folder) and document, into
// sw. Without it nothing else can be checked: throws GraphValidationError with every error so far.
void read_base(const json& doc, const std::string& dir, Sweep& sw, std::vector<GraphError>& errors) {
  if (!doc.contains("base") || !doc["base"].is_string()) {
    errors.push_back({"base", "expected the path of the base graph, relative to the sweep file"});
    throw GraphValidationError(std::move(errors));
  }
  sw.base_file = fs::path(dir) / doc["base"].get<std::string>();
  try {
    sw.base_doc = read_json_file(sw.base_file);
  } catch (const std::exception& e) {
    errors.push_back({"base", e.what()});
    throw GraphValidationError(std::move(errors));
  }
}

// parse: the overrides every variant starts from: the sweep's set_files (in order), then its "set".
std::vector<Override> common_overrides(const json& doc, const std::string& dir, std::vector<GraphError>& errors) {
  std::vector<Override> common_sets;
  if (doc.contains("set_files")) common_sets = set_files_of(doc["set_files"], dir, "set_files", errors);
  json common = doc.value("set", json::object());
  if (!common.is_object()) errors.push_back({"set", "expected an object of overrides {\"key\": value}"});
  if (common.is_object())
    for (auto& o : overrides_of(common, dir)) common_sets.push_back(std::move(o));
  return common_sets;
}

// parse: "outputs", the graph outputs every variant computes (empty: all).
std::vector<std::string> sweep_outputs(const json& doc, std::vector<GraphError>& errors) {
  if (!doc.contains("outputs")) return {};
  if (doc["outputs"].is_array() && std::all_of(doc["outputs"].begin(), doc["outputs"].end(), [](const json& j) { return j.is_string(); }))
    return doc["outputs"].get<std::vector<std::string>>();
  errors.push_back({"outputs", "expected an array of graph output names"});
  return {};
}

// One axis of the product: a grid key (override values) or a swapped node (alternatives).
struct Axis {
  std::string key;
  bool is_swap;
  std::vector<json> values;
};

// variants: the axes of "grid" (in key order), then of "swaps".
std::vector<Axis> sweep_axes(const json& doc, std::vector<GraphError>& errors) {
  std::vector<Axis> axes;
  if (doc.contains("grid")) {
    if (!doc["grid"].is_object()) errors.push_back({"grid", "expected {\"key\": [values...]}"});
    else
      for (auto it = doc["grid"].begin(); it != doc["grid"].end(); ++it) {
        if (!it.value().is_array() || it.value().empty()) {
          errors.push_back({"grid." + it.key(), "expected a non-empty array of values"});
          continue;
        }
        axes.push_back({it.key(), false, std::vector<json>(it.value().begin(), it.value().end())});
      }
  }
  if (doc.contains("swaps")) {
    if (!doc["swaps"].is_object()) errors.push_back({"swaps", "expected {\"node id\": [swap, ...]}"});
    else
      for (auto it = doc["swaps"].begin(); it != doc["swaps"].end(); ++it) {
        json alts = it.value().is_array() ? it.value() : json::array({it.value()});
        if (alts.empty()) {
          errors.push_back({"swaps." + it.key(), "expected at least one swap"});
          continue;  // an axis without values has no product: it once crashed product_variants
        }
        for (size_t i = 0; i < alts.size(); ++i) check_swap(alts[i], "swaps." + it.key() + "[" + std::to_string(i) + "]", errors);
        axes.push_back({it.key(), true, std::vector<json>(alts.begin(), alts.end())});
      }
  }
  return axes;
}

// variants: one per combination of the axes' values (the last axis varies fastest), named
// "key=label,key=label"; none without axes.
std::vector<SweepVariant> product_variants(const std::vector<Axis>& axes, const std::vector<Override>& common_sets,
                                           const std::string& dir) {
  std::vector<SweepVariant> variants;
  if (axes.empty()) return variants;
  std::vector<size_t> idx(axes.size(), 0);
  for (;;) {
    SweepVariant v;
    v.sets = common_sets;
    std::string name;
    for (size_t a = 0; a < axes.size(); ++a) {
      const json& val = axes[a].values[idx[a]];
      std::string label = axes[a].is_swap ? swap_label(val) : value_text(val);
      name += (name.empty() ? "" : ",") + axes[a].key + "=" + label;
      if (axes[a].is_swap) {
        v.swaps[axes[a].key] = val;
        v.overrides[axes[a].key] = label;
      } else {
        v.sets.push_back({axes[a].key, replace_in_strings(val, "${sweep_dir}", dir), {}});
        v.overrides[axes[a].key] = val;
      }
    }
    v.name = name;
    variants.push_back(std::move(v));
    size_t a = axes.size();
    while (a-- > 0) {
      if (++idx[a] < axes[a].values.size()) break;
      idx[a] = 0;
    }
    if (a == static_cast<size_t>(-1)) break;
  }
  return variants;
}

// variants: one entry of "variants" ({"name", "set_files"?, "set"?, "swap"?}) at `path`; nullopt
// when it has no name.
std::optional<SweepVariant> listed_variant(const json& e, const std::string& path, const std::vector<Override>& common_sets,
                                           const std::string& dir, std::vector<GraphError>& errors) {
  if (!e.is_object() || !e.contains("name") || !e["name"].is_string()) {
    errors.push_back({path, "expected {\"name\": \"...\", \"set\"?: {...}, \"swap\"?: {...}}"});
    return std::nullopt;
  }
  SweepVariant v;
  v.name = e["name"].get<std::string>();
  v.sets = common_sets;
  for (auto it = e.begin(); it != e.end(); ++it)
    if (it.key() != "name" && it.key() != "set_files" && it.key() != "set" && it.key() != "swap" && it.key() != "doc")
      errors.push_back({path + "." + it.key(), "unknown key (allowed: name, set_files, set, swap, doc)"});
  if (e.contains("set_files"))
    for (auto& o : set_files_of(e["set_files"], dir, path + ".set_files", errors)) {
      v.overrides[o.key] = o.value;
      v.sets.push_back(std::move(o));
    }
  if (e.contains("set")) {
    if (!e["set"].is_object()) errors.push_back({path + ".set", "expected an object"});
    else
      for (auto& o : overrides_of(e["set"], dir)) {
        v.overrides[o.key] = o.value;
        v.sets.push_back(std::move(o));
      }
  }
  if (e.contains("swap")) {
    if (!e["swap"].is_object()) errors.push_back({path + ".swap", "expected {\"node id\": swap}"});
    else
      for (auto it = e["swap"].begin(); it != e["swap"].end(); ++it) {
        check_swap(it.value(), path + ".swap." + it.key(), errors);
        v.swaps[it.key()] = it.value();
        v.overrides[it.key()] = swap_label(it.value());
      }
  }
  return v;
}

// variants: every entry of "variants", in order.
std::vector<SweepVariant> listed_variants(const json& doc, const std::vector<Override>& common_sets, const std::string& dir,
                                          std::vector<GraphError>& errors) {
  std::vector<SweepVariant> variants;
  if (!doc.contains("variants")) return variants;
  if (!doc["variants"].is_array()) {
    errors.push_back({"variants", "expected an array of {\"name\", \"set\", \"swap\"}"});
    return variants;
  }
  for (size_t i = 0; i < doc["variants"].size(); ++i)
    if (auto v = listed_variant(doc["variants"][i], "variants[" + std::to_string(i) + "]", common_sets, dir, errors))
      variants.push_back(std::move(*v));
  return variants;
}

// variants: without grid, swaps or variants, the base graph with the common overrides alone.
SweepVariant base_variant(const std::vector<Override>& common_sets) {
  SweepVariant v;
  v.name = "base";
  v.sets = common_sets;
  return v;
}

// check: no two variants share a name.
void check_variant_names(const std::vector<SweepVariant>& variants, std::vector<GraphError>& errors) {
  std::set<std::string> names;
  for (const auto& v : variants)
    if (!names.insert(v.name).second) errors.push_back({"variants", "two variants are named '" + v.name + "'"});
}

// check: every variant's graph builds and has the sweep's outputs, before any runs; a variant's
// errors are prefixed "variants[i] (name)".
void check_variants_build(const Sweep& sw, const Registry& registry, std::vector<GraphError>& errors) {
  for (size_t i = 0; i < sw.variants.size(); ++i) {
    try {
      Graph g = build_variant_graph(sw, sw.variants[i], registry);
      for (const auto& name : sw.outputs)
        if (std::none_of(g.outputs.begin(), g.outputs.end(), [&](const auto& o) { return o.first == name; }))
          errors.push_back({"outputs", "the base graph has no output '" + name + "'"});
    } catch (const GraphValidationError& e) {
      for (const auto& err : e.errors())
        errors.push_back({"variants[" + std::to_string(i) + "] (" + sw.variants[i].name + ")" +
                              (err.path.empty() ? "" : ": " + err.path),
                          err.message});
    }
  }
}

}  // namespace

Sweep parse_sweep(const json& doc, const fs::path& file, const Registry& registry, const std::vector<Override>& extra) {
  std::vector<GraphError> errors;
  Sweep sw;
  sw.file = file;
  const std::string dir = fs::absolute(file).parent_path().string();
  if (!doc.is_object()) throw GraphValidationError(std::vector<GraphError>{{"", "a sweep is a JSON object with \"base\""}});
  check_sweep_keys(doc, errors);
  read_base(doc, dir, sw, errors);
  // Precedence, later wins: the sweep's set_files (in order), its "set", the variant's set_files,
  // its "set" (or grid values), then the command line (`extra`: --set-file, then --set).
  const std::vector<Override> common_sets = common_overrides(doc, dir, errors);
  sw.outputs = sweep_outputs(doc, errors);
  sw.variants = product_variants(sweep_axes(doc, errors), common_sets, dir);
  for (auto& v : listed_variants(doc, common_sets, dir, errors)) sw.variants.push_back(std::move(v));
  if (sw.variants.empty()) sw.variants.push_back(base_variant(common_sets));
  for (auto& v : sw.variants) v.sets.insert(v.sets.end(), extra.begin(), extra.end());
  check_variant_names(sw.variants, errors);
  if (!errors.empty()) throw GraphValidationError(std::move(errors));
  check_variants_build(sw, registry, errors);
  if (!errors.empty()) throw GraphValidationError(std::move(errors));
  return sw;
}

Sweep load_sweep(const fs::path& file, const Registry& registry, const std::vector<Override>& extra) {
  return parse_sweep(read_json_file(file), file, registry, extra);
}

Graph build_variant_graph(const Sweep& sw, const SweepVariant& v, const Registry& registry) {
  const fs::path base_dir = fs::absolute(sw.base_file).parent_path();
  std::vector<GraphError> errors;
  // Includes first, so that a swap names a node by its expanded id ("crf_fit") like --set does.
  ExpandedGraph expanded = expand_includes(sw.base_doc, base_dir, errors);
  if (!errors.empty()) throw GraphValidationError(std::move(errors));
  json& doc = expanded.doc;
  for (auto it = v.swaps.begin(); it != v.swaps.end(); ++it) {
    const std::string& id = it.key();
    const json& swap = it.value();
    json* node = nullptr;
    if (doc.contains("nodes") && doc["nodes"].is_array())
      for (size_t k = 0; k < doc["nodes"].size(); ++k)
        if (json& n = doc["nodes"][k]; n.is_object() && n.value("id", "") == id) {
          node = &n;
          if (k < expanded.origins.size()) {  // its params are the swap's now
            expanded.origins[k].param_paths.clear();
            expanded.origins[k].text_params.clear();
          }
        }
    if (!node) {
      errors.push_back({"swap " + id, "no node '" + id + "' in the base graph"});
      continue;
    }
    const std::string type = swap.value("type", "");
    const NodeDef* def = registry.find_node(type);
    if (!def) {
      errors.push_back({"swap " + id + ".type", registry.unknown_node_message(type)});
      continue;
    }
    (*node)["type"] = type;
    (*node)["params"] = swap.value("params", json::object());
    json inputs = json::object();
    if (node->contains("inputs") && (*node)["inputs"].is_object())
      for (auto in = (*node)["inputs"].begin(); in != (*node)["inputs"].end(); ++in)
        if (def->schema.find_input(in.key())) inputs[in.key()] = in.value();  // keep the wiring the new type has
    if (swap.contains("inputs"))
      for (auto in = swap["inputs"].begin(); in != swap["inputs"].end(); ++in) inputs[in.key()] = in.value();
    (*node)["inputs"] = inputs;
  }
  if (!errors.empty()) throw GraphValidationError(std::move(errors));
  Graph g = build_graph(expanded, registry, v.sets, base_dir, errors);
  if (!errors.empty()) throw GraphValidationError(std::move(errors));
  g.file = sw.base_file;
  return g;
}

std::vector<SweepRow> run_sweep(const Sweep& sw, const Registry& registry, const SweepOptions& options) {
  std::vector<SweepRow> rows;
  for (size_t i = 0; i < sw.variants.size(); ++i) {
    if (!options.only.empty() && std::find(options.only.begin(), options.only.end(), i) == options.only.end()) continue;
    const SweepVariant& v = sw.variants[i];
    Graph g = build_variant_graph(sw, v, registry);
    RunOptions ro;
    ro.outputs = sw.outputs;
    ro.cache = options.cache;
    ro.threads = options.threads;
    ro.progress = options.progress;
    ro.cancel = options.cancel;
    ro.fail_fast = options.fail_fast;
    ro.log = options.log;
    if (options.progress) std::fprintf(stderr, "== variant %zu/%zu: %s\n", i + 1, sw.variants.size(), v.name.c_str());
    SweepRow row{v.name, v.overrides, run_graph(g, registry, ro), {}};
    if (options.on_variant) options.on_variant(i, v, row.result);
    const bool cancelled = row.result.status == RunResult::Status::Cancelled;
    rows.push_back(std::move(row));
    if (cancelled) break;
  }
  return rows;
}

json sweep_results_json(const std::vector<SweepRow>& rows) {
  json variants = json::array();
  for (const auto& r : rows) {
    json node_seconds = json::object();
    for (const auto& n : r.result.nodes) node_seconds[n.id] = n.compute_seconds;
    json j{{"name", r.variant},
           {"overrides", r.overrides},
           {"status", status_name(r)},
           {"seconds", r.result.seconds},
           {"compute_seconds", compute_seconds(r.result)},
           {"ran", r.result.count(NodeStatus::Ran)},
           {"cached", r.result.count(NodeStatus::Cached)},
           {"skipped", r.result.count(NodeStatus::Skipped)},
           {"failed", r.result.count(NodeStatus::Failed)},
           {"cancelled", r.result.count(NodeStatus::Cancelled)},
           {"node_seconds", node_seconds},
           {"metrics", r.result.metrics}};
    if (!r.result.error.empty()) j["error"] = r.result.error;
    if (!r.missing.empty()) j["error"] = r.missing;
    variants.push_back(std::move(j));
  }
  return json{{"variants", variants}};
}

std::string sweep_results_csv(const std::vector<SweepRow>& rows) {
  Columns c = columns_of(rows);
  std::ostringstream s;
  s << "variant";
  for (const auto& o : c.overrides) s << "," << csv_field(o);
  s << ",status,seconds,compute_seconds";
  for (const auto& n : c.nodes) s << "," << csv_field("time." + n);
  for (const auto& m : c.metrics) s << "," << csv_field(m);
  s << "\n";
  for (const auto& r : rows) {
    s << csv_field(r.variant);
    for (const auto& o : c.overrides) s << "," << (r.overrides.contains(o) ? csv_field(value_text(r.overrides[o])) : "");
    s << "," << status_name(r) << "," << num(r.result.seconds) << "," << num(compute_seconds(r.result));
    for (const auto& n : c.nodes) {
      const NodeRecord* rec = r.result.find(n);
      s << "," << (rec ? num(rec->compute_seconds) : "");
    }
    for (const auto& m : c.metrics) {
      auto it = r.result.metrics.find(m);
      s << "," << (it != r.result.metrics.end() ? num(it->second) : "");
    }
    s << "\n";
  }
  return s.str();
}

std::string sweep_results_markdown(const std::vector<SweepRow>& rows, const std::string& title) {
  Columns c = columns_of(rows);
  std::ostringstream s;
  s << "# " << title << "\n\n";
  s << "`seconds`: wall time of the variant inside this sweep (shared nodes came from the cache); "
       "`compute s`: what the variant costs from a cold cache (sum of its nodes' compute times).\n\n";
  s << "| variant |";
  for (const auto& o : c.overrides) s << " " << o << " |";
  s << " status | seconds | compute s |";
  for (const auto& m : c.metrics) s << " " << m << " |";
  s << "\n|---|";
  for (size_t i = 0; i < c.overrides.size() + 3 + c.metrics.size(); ++i) s << "---|";
  s << "\n";
  for (const auto& r : rows) {
    s << "| " << r.variant << " |";
    for (const auto& o : c.overrides) s << " " << (r.overrides.contains(o) ? value_text(r.overrides[o]) : "") << " |";
    s << " " << status_name(r) << " | " << num(r.result.seconds) << " | " << num(compute_seconds(r.result)) << " |";
    for (const auto& m : c.metrics) {
      auto it = r.result.metrics.find(m);
      s << " " << (it != r.result.metrics.end() ? num(it->second) : "") << " |";
    }
    s << "\n";
  }
  s << "\n## Per-node compute seconds\n\n| variant |";
  for (const auto& n : c.nodes) s << " " << n << " |";
  s << "\n|---|";
  for (size_t i = 0; i < c.nodes.size(); ++i) s << "---|";
  s << "\n";
  for (const auto& r : rows) {
    s << "| " << r.variant << " |";
    for (const auto& n : c.nodes) {
      const NodeRecord* rec = r.result.find(n);
      s << " " << (rec ? num(rec->compute_seconds) + (rec->from_cache ? " (c)" : "") : "") << " |";
    }
    s << "\n";
  }
  s << "\n(c): reused from the cache in this sweep.\n";
  bool any_error = false;
  for (const auto& r : rows) {
    if (r.result.error.empty() && r.missing.empty()) continue;
    if (!any_error) s << "\n## Errors\n\n";
    any_error = true;
    if (!r.missing.empty()) {
      s << "- " << r.variant << ": no result: " << r.missing << "\n";
      continue;
    }
    if (r.result.failures.empty()) {
      s << "- " << r.variant << ": " << r.result.error << "\n";
      continue;
    }
    for (const auto& f : r.result.failures) s << "- " << r.variant << ": " << f.str() << "\n";
    if (!r.result.cancelled.empty())
      s << "- " << r.variant << ": " << r.result.cancelled.size() << " dependant node(s) cancelled\n";
  }
  return s.str();
}

void write_sweep_results(const std::vector<SweepRow>& rows, const fs::path& dir, const std::string& title) {
  fs::create_directories(dir / "variants");
  auto write = [&](const fs::path& p, const std::string& text) {
    fs::path tmp = p;
    tmp += ".tmp." + std::to_string(::getpid());
    {
      std::ofstream out(tmp);
      out << text;
      if (!out) throw std::runtime_error("cannot write " + p.string());
    }
    fs::rename(tmp, p);
  };
  json results = sweep_results_json(rows);
  for (size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].missing.empty()) continue;
    std::string name = std::to_string(i) + "-" + file_safe(rows[i].variant) + ".report.json";
    write_report(rows[i].result, dir / "variants" / name);
    results["variants"][i]["report"] = "variants/" + name;
  }
  write(dir / "results.json", results.dump(2) + "\n");
  write(dir / "results.csv", sweep_results_csv(rows));
  write(dir / "results.md", sweep_results_markdown(rows, title));
}

std::optional<SweepRow> read_variant_result(const fs::path& dir, const SweepVariant& variant, std::string* why) {
  auto fail = [&](const std::string& w) -> std::optional<SweepRow> {
    if (why) *why = w;
    return std::nullopt;
  };
  const fs::path results = dir / "results.json";
  std::error_code ec;
  if (!fs::exists(results, ec)) return fail("no " + results.string());
  json doc;
  try {
    std::ifstream in(results);
    doc = json::parse(in);
  } catch (const std::exception& e) {
    return fail(results.string() + ": " + e.what());
  }
  // results.json and the report are each renamed into place, but not together: a task killed
  // between the two leaves a results.json whose report is absent, which reads as no result.
  if (!doc.contains("variants") || !doc["variants"].is_array() || doc["variants"].size() != 1)
    return fail(results.string() + ": expected the row of one variant");
  const json& v = doc["variants"][0];
  if (v.value("name", std::string()) != variant.name)
    return fail(results.string() + ": holds variant '" + v.value("name", std::string()) + "', not '" + variant.name + "'");
  const fs::path report = dir / v.value("report", std::string());
  try {
    std::ifstream in(report);
    if (!in) return fail("no report " + report.string());
    SweepRow row{variant.name, variant.overrides, run_result_from_report(json::parse(in)), {}};
    return row;
  } catch (const std::exception& e) {
    return fail(report.string() + ": " + e.what());
  }
}

}  // namespace iif
