#include "iif/node.h"

namespace iif {

const char* to_string(ParamType t) {
  switch (t) {
    case ParamType::Bool: return "bool";
    case ParamType::Int: return "int";
    case ParamType::Float: return "float";
    case ParamType::String: return "string";
    case ParamType::Enum: return "enum";
    case ParamType::Json: return "json";
  }
  return "?";
}

const char* to_string(CachePolicy p) {
  switch (p) {
    case CachePolicy::Disk: return "disk";
    case CachePolicy::Memory: return "memory";
    case CachePolicy::None: return "none";
  }
  return "?";
}

NodeSchema& NodeSchema::input(std::string name, std::string type, std::string d) {
  inputs.push_back({std::move(name), std::move(type), true, std::move(d)});
  return *this;
}
NodeSchema& NodeSchema::optional_input(std::string name, std::string type, std::string d) {
  inputs.push_back({std::move(name), std::move(type), false, std::move(d)});
  return *this;
}
NodeSchema& NodeSchema::output(std::string name, std::string type, std::string d) {
  outputs.push_back({std::move(name), std::move(type), true, std::move(d)});
  return *this;
}
NodeSchema& NodeSchema::param_bool(std::string name, bool def, std::string d) {
  params.push_back({std::move(name), ParamType::Bool, def, {}, {}, {}, std::move(d)});
  return *this;
}
NodeSchema& NodeSchema::param_int(std::string name, int64_t def, std::optional<double> mn, std::optional<double> mx,
                                  std::string d) {
  params.push_back({std::move(name), ParamType::Int, def, mn, mx, {}, std::move(d)});
  return *this;
}
NodeSchema& NodeSchema::param_float(std::string name, double def, std::optional<double> mn,
                                    std::optional<double> mx, std::string d) {
  params.push_back({std::move(name), ParamType::Float, def, mn, mx, {}, std::move(d)});
  return *this;
}
NodeSchema& NodeSchema::param_string(std::string name, std::optional<std::string> def, std::string d) {
  params.push_back(
      {std::move(name), ParamType::String, def ? nlohmann::json(*def) : nlohmann::json(), {}, {}, {}, std::move(d)});
  return *this;
}
NodeSchema& NodeSchema::param_enum(std::string name, std::string def, std::vector<std::string> choices,
                                   std::string d) {
  params.push_back({std::move(name), ParamType::Enum, def, {}, {}, std::move(choices), std::move(d)});
  return *this;
}
NodeSchema& NodeSchema::param_json(std::string name, nlohmann::json def, std::string d) {
  params.push_back({std::move(name), ParamType::Json, std::move(def), {}, {}, {}, std::move(d)});
  return *this;
}

const PortSpec* NodeSchema::find_input(std::string_view name) const {
  for (const auto& p : inputs)
    if (p.name == name) return &p;
  return nullptr;
}
const PortSpec* NodeSchema::find_output(std::string_view name) const {
  for (const auto& p : outputs)
    if (p.name == name) return &p;
  return nullptr;
}
const ParamSpec* NodeSchema::find_param(std::string_view name) const {
  for (const auto& p : params)
    if (p.name == name) return &p;
  return nullptr;
}

nlohmann::json NodeSchema::to_json() const {
  nlohmann::json j;
  j["id"] = id;
  j["version"] = version;
  j["doc"] = doc;
  auto ports = [](const std::vector<PortSpec>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& p : v) a.push_back({{"name", p.name}, {"type", p.type}, {"required", p.required}, {"doc", p.doc}});
    return a;
  };
  j["inputs"] = ports(inputs);
  j["outputs"] = ports(outputs);
  nlohmann::json ps = nlohmann::json::array();
  for (const auto& p : params) {
    nlohmann::json e{{"name", p.name}, {"type", to_string(p.type)}, {"default", p.default_value}, {"doc", p.doc}};
    if (p.min) e["min"] = *p.min;
    if (p.max) e["max"] = *p.max;
    if (!p.choices.empty()) e["choices"] = p.choices;
    ps.push_back(e);
  }
  j["params"] = ps;
  return j;
}

}  // namespace iif
