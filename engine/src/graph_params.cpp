// A node's parameters against its schema: type and range checks, canonical values, defaults.
#include "graph_params.h"

#include <algorithm>
#include <cmath>

#include "error_text.h"

namespace iif {

using nlohmann::json;

std::string param_type_text(const ParamSpec& p) {
  switch (p.type) {
    case ParamType::Bool: return "boolean";
    case ParamType::String: return "string";
    case ParamType::Json: return "JSON";
    case ParamType::Enum: {
      std::vector<std::string> q;
      for (const auto& c : p.choices) q.push_back("\"" + c + "\"");
      return "one of " + join(q);
    }
    case ParamType::Int:
    case ParamType::Float: {
      std::string t = p.type == ParamType::Int ? "integer" : "number";
      if (p.min && p.max) return t + " in [" + format_bound(*p.min) + ", " + format_bound(*p.max) + "]";
      if (p.min) return t + " >= " + format_bound(*p.min);
      if (p.max) return t + " <= " + format_bound(*p.max);
      return t;
    }
  }
  return "?";
}

std::string expected_text(const ParamSpec& p) { return "expected " + param_type_text(p); }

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

bool is_required(const ParamSpec& p) { return p.default_value.is_null() && p.type != ParamType::Json; }

json canonical_default(const ParamSpec& p) {
  return p.type == ParamType::Float ? json(p.default_value.get<double>()) : p.default_value;
}

// One node's parameters outside a graph (run_node, iif/testing.h): the same checks, with paths
// "params.<name>" and shorter messages than a graph's.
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
    if (is_required(spec))
      errors.push_back({"params." + spec.name, "missing required parameter"});
    else
      params[spec.name] = canonical_default(spec);
  }
  if (!errors.empty()) throw GraphValidationError(std::move(errors));
  return params;
}

}  // namespace iif
