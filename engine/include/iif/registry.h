// The registry of node definitions and value types: built-ins register statically,
// plugins through their entry point (plugin.h).
#pragma once
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "iif/node.h"
#include "iif/value.h"

namespace iif {

struct TypeInfo {
  std::string name;
  uint32_t version = 1;
  std::string doc;
  std::function<ValuePtr(Reader&)> deserialize;
};

// A plugin that load_plugins() could not load: the file as named, and why (the dlopen error,
// a missing entry point, an ABI / SDK / nlohmann-json / C++ library mismatch naming both
// sides, a registration error or an id clash).
struct PluginFailure {
  std::string path;
  std::string reason;
  std::string message() const { return "plugin " + path + ": " + reason; }
};

template <class T>
TypeInfo type_info_of() {
  return {T::kTypeName, T::kTypeVersion, T::kTypeDoc, [](Reader& r) -> ValuePtr { return T::deserialize(r); }};
}

class Registry {
 public:
  // A registry holding every built-in node and type linked into this program.
  static Registry with_builtins();

  // Throws std::runtime_error naming both sources when the id is already taken.
  void add_node(NodeDef def, std::string source = "built-in");
  void add_type(TypeInfo info, std::string source = "built-in");
  template <class T>
  void add_type(std::string source = "built-in") {
    add_type(type_info_of<T>(), std::move(source));
  }

  const NodeDef* find_node(std::string_view id) const;
  const TypeInfo* find_type(std::string_view name) const;
  std::string node_source(std::string_view id) const;
  std::vector<const NodeDef*> nodes() const;  // sorted by id
  std::vector<const TypeInfo*> types() const;

  // Loads a plugin shared library; the same file (by canonical path) twice is a no-op.
  // Throws std::runtime_error "plugin <file>: <reason>" when it cannot be loaded (see
  // PluginFailure); a refused plugin registers nothing.
  void load_plugin(const std::filesystem::path& path);
  // Every plugin file named by --plugin paths and by the IIF_PLUGIN_PATH environment variable
  // (':'-separated files or folders; a folder contributes its *.so files). Never throws for a
  // bad plugin: one stale library must not stop the commands that do not need it. Each failure
  // is recorded once (failed_plugins()), and a graph naming a node type that is not registered
  // gets an error that names those failures (unknown_node_message()).
  void load_plugins(const std::vector<std::filesystem::path>& paths, bool use_env = true);
  const std::vector<PluginFailure>& failed_plugins() const { return failed_plugins_; }
  // "unknown node type 'x' ..." followed by every plugin that failed to load and why, since one
  // of them may have provided the type.
  std::string unknown_node_message(std::string_view id) const;

 private:
  std::map<std::string, NodeDef, std::less<>> nodes_;
  std::map<std::string, std::string, std::less<>> node_sources_;
  std::map<std::string, TypeInfo, std::less<>> types_;
  std::map<std::string, std::string, std::less<>> type_sources_;
  std::vector<std::string> loaded_plugins_;
  std::vector<PluginFailure> failed_plugins_;
};

// Static registration of built-ins: IIF_REGISTER_NODE(fn) where fn() returns a NodeDef,
// IIF_REGISTER_TYPE(T) for a value type. One line at the bottom of the file.
using Registration = std::function<void(Registry&)>;
std::vector<Registration>& builtin_registrations();
struct StaticRegistrar {
  explicit StaticRegistrar(Registration r) { builtin_registrations().push_back(std::move(r)); }
};

#define IIF_CONCAT_INNER(a, b) a##b
#define IIF_CONCAT(a, b) IIF_CONCAT_INNER(a, b)
#define IIF_REGISTER_NODE(make_def) \
  static ::iif::StaticRegistrar IIF_CONCAT(iif_node_registrar_, __LINE__)([](::iif::Registry& r) { r.add_node(make_def()); })
#define IIF_REGISTER_TYPE(T) \
  static ::iif::StaticRegistrar IIF_CONCAT(iif_type_registrar_, __LINE__)([](::iif::Registry& r) { r.add_type<T>(); })

}  // namespace iif
