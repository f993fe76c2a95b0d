// Loading plugin shared libraries (plugin.h): dlopen, the build information check, the entry
// point. A plugin registers into a scratch registry first, so that a refused plugin (ABI, id
// clash) leaves the host's registry as it was. load_plugins() records failures instead of
// throwing: a stale library in IIF_PLUGIN_PATH must not stop commands that do not need it.
#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "iif/plugin.h"
#include "iif/registry.h"

namespace iif {
namespace fs = std::filesystem;

namespace {

// Thrown by load_plugin: the message is "plugin <path>: <reason>", the parts kept for the record.
struct PluginLoadError : std::runtime_error {
  PluginLoadError(std::string path_, std::string reason_)
      : std::runtime_error("plugin " + path_ + ": " + reason_), path(std::move(path_)), reason(std::move(reason_)) {}
  std::string path, reason;
};

// dlopen's message, with a hint when the undefined symbol says which build differs.
std::string dlopen_reason(const char* error) {
  std::string e = error ? error : "unknown dlopen error";
  std::string r = "cannot load: " + e;
  if (e.find("undefined symbol") != std::string::npos) {
    if (e.find("iif_domain_headers_") != std::string::npos)  // iif_domain_guard.cpp (nodes/CMakeLists.txt)
      r += " (the plugin was built against the domain headers of another iif build (SDK component domain); "
           "rebuild it against this program's)";
    else if (e.find("json_abi") != std::string::npos)
      r += " (the plugin was built against another nlohmann-json version; rebuild it against the host's)";
    else if (e.find("_ZN3iif") != std::string::npos || e.find("_ZNK3iif") != std::string::npos)
      r += " (the plugin was built against another iif SDK; rebuild it)";
  }
  return r;
}

}  // namespace

void Registry::load_plugin(const fs::path& path) {
  std::error_code ec;
  fs::path canonical = fs::canonical(path, ec);
  if (ec) throw PluginLoadError(path.string(), "cannot open: " + ec.message());
  const std::string source = canonical.string();
  for (const auto& p : loaded_plugins_)
    if (p == source) return;  // the same file twice is a no-op

  // RTLD_GLOBAL is not needed: a plugin talks to the host only through the registry it is given.
  void* handle = ::dlopen(source.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw PluginLoadError(source, dlopen_reason(::dlerror()));
  auto refuse = [&](std::string reason) {
    ::dlclose(handle);
    throw PluginLoadError(source, std::move(reason));
  };
  auto entry = reinterpret_cast<iif_plugin_entry_fn>(::dlsym(handle, "iif_plugin_entry"));
  if (!entry) refuse("no iif_plugin_entry symbol (was it built with IIF_PLUGIN?)");

  // What the plugin was compiled with, read before any of its C++ code runs.
  const iif_build_info host = this_build_info();
  auto info_fn = reinterpret_cast<iif_plugin_build_info_fn>(::dlsym(handle, "iif_plugin_build_info"));
  if (!info_fn) {
    // Plugins of ABI 1 export only the entry point: ask it for its ABI without a registry (a
    // plugin built for another ABI answers without touching it).
    uint32_t abi = entry(0, nullptr);
    if (abi != IIF_ABI_VERSION)
      refuse("built for iif ABI version " + std::to_string(abi) + ", this host has ABI version " +
             std::to_string(IIF_ABI_VERSION) + "; rebuild the plugin");
    refuse("no iif_plugin_build_info symbol (was it built with IIF_PLUGIN from this SDK?)");
  }
  const iif_build_info* info = info_fn();
  if (!info) refuse("iif_plugin_build_info returned nothing");
  if (std::string m = build_mismatch(*info, host); !m.empty()) refuse(std::move(m));

  // From here on the handle stays open, also on failure: the scratch registry may hold
  // functions whose code lives in the library, and it is destroyed after the throw.
  Registry scratch;
  uint32_t abi = 0;
  try {
    abi = entry(IIF_ABI_VERSION, &scratch);
  } catch (const std::exception& e) {
    throw PluginLoadError(source, std::string("registration failed: ") + e.what());
  }
  if (abi != IIF_ABI_VERSION)
    throw PluginLoadError(source, "built for iif ABI version " + std::to_string(abi) + ", this host has ABI version " +
           std::to_string(IIF_ABI_VERSION) + "; rebuild the plugin");
  // Check every id before adding any, so that a clash leaves the registry unchanged.
  for (const auto& [id, def] : scratch.nodes_)
    if (auto it = node_sources_.find(id); it != node_sources_.end())
      throw PluginLoadError(source, "node id '" + id + "' is registered twice: by " + it->second + " and by " + source);
  for (const auto& [name, info] : scratch.types_)
    if (auto it = type_sources_.find(name); it != type_sources_.end() && it->second != "built-in")
      throw PluginLoadError(source, "value type '" + name + "' is registered twice: by " + it->second + " and by " + source);
  for (auto& [id, def] : scratch.nodes_) add_node(std::move(def), source);
  for (auto& [name, info] : scratch.types_)
    if (!type_sources_.count(name)) add_type(std::move(info), source);
  loaded_plugins_.push_back(source);
  // The handle stays open for the life of the process: registered functions live in it.
}

void Registry::load_plugins(const std::vector<fs::path>& paths, bool use_env) {
  std::vector<fs::path> all = paths;
  if (use_env)
    if (const char* env = std::getenv("IIF_PLUGIN_PATH"); env && *env) {
      std::stringstream ss(env);
      std::string item;
      while (std::getline(ss, item, ':'))
        if (!item.empty()) all.emplace_back(item);
    }
  auto try_load = [this](const fs::path& lib) {
    try {
      load_plugin(lib);
    } catch (const PluginLoadError& e) {
      for (const auto& f : failed_plugins_)
        if (f.path == e.path) return;  // named twice (--plugin and IIF_PLUGIN_PATH): reported once
      failed_plugins_.push_back({e.path, e.reason});
    } catch (const std::exception& e) {
      failed_plugins_.push_back({lib.string(), e.what()});
    }
  };
  for (const auto& p : all) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<fs::path> libs;
      for (const auto& e : fs::directory_iterator(p, ec))
        if (e.path().extension() == ".so") libs.push_back(e.path());
      std::sort(libs.begin(), libs.end());
      for (const auto& lib : libs) try_load(lib);
    } else {
      try_load(p);
    }
  }
}

std::string Registry::unknown_node_message(std::string_view id) const {
  std::string m = "unknown node type '" + std::string(id) + "'";
  if (failed_plugins_.empty()) return m + " (see `iif nodes`)";
  m += failed_plugins_.size() == 1 ? "; it may come from a plugin that failed to load: "
                                   : "; it may come from one of the plugins that failed to load: ";
  for (size_t i = 0; i < failed_plugins_.size(); ++i) m += (i ? "; " : "") + failed_plugins_[i].message();
  return m;
}

}  // namespace iif
