#include "iif/registry.h"

#include <stdexcept>

namespace iif {

std::vector<Registration>& builtin_registrations() {
  static std::vector<Registration> list;
  return list;
}

Registry Registry::with_builtins() {
  Registry r;
  for (const auto& reg : builtin_registrations()) reg(r);
  return r;
}

void Registry::add_node(NodeDef def, std::string source) {
  const std::string id = def.schema.id;
  if (auto it = node_sources_.find(id); it != node_sources_.end())
    throw std::runtime_error("node id '" + id + "' is registered twice: by " + it->second + " and by " + source);
  node_sources_[id] = source;
  nodes_.emplace(id, std::move(def));
}

void Registry::add_type(TypeInfo info, std::string source) {
  if (auto it = type_sources_.find(info.name); it != type_sources_.end()) {
    if (it->second == source) return;  // same library registering its type again
    throw std::runtime_error("value type '" + info.name + "' is registered twice: by " + it->second + " and by " +
                             source);
  }
  type_sources_[info.name] = source;
  std::string name = info.name;
  types_.emplace(std::move(name), std::move(info));
}

const NodeDef* Registry::find_node(std::string_view id) const {
  auto it = nodes_.find(id);
  return it == nodes_.end() ? nullptr : &it->second;
}

const TypeInfo* Registry::find_type(std::string_view name) const {
  auto it = types_.find(name);
  return it == types_.end() ? nullptr : &it->second;
}

std::string Registry::node_source(std::string_view id) const {
  auto it = node_sources_.find(id);
  return it == node_sources_.end() ? std::string() : it->second;
}

std::vector<const NodeDef*> Registry::nodes() const {
  std::vector<const NodeDef*> v;
  for (const auto& [id, def] : nodes_) v.push_back(&def);
  return v;
}

std::vector<const TypeInfo*> Registry::types() const {
  std::vector<const TypeInfo*> v;
  for (const auto& [name, t] : types_) v.push_back(&t);
  return v;
}

// load_plugin / load_plugins: see plugin_loader.cpp.

}  // namespace iif
