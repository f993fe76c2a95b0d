// Loading plugin shared libraries (plugin.h): dlopen, the iif_plugin_entry symbol, the ABI check.
// A plugin registers into a scratch registry first, so that a refused plugin (ABI, id clash)
// leaves the host's registry as it was.
#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "iif/plugin.h"
#include "iif/registry.h"

namespace iif {
namespace fs = std::filesystem;

void Registry::load_plugin(const fs::path& path) {
  std::error_code ec;
  fs::path canonical = fs::canonical(path, ec);
  if (ec) throw std::runtime_error("plugin " + path.string() + ": cannot open: " + ec.message());
  const std::string source = canonical.string();
  for (const auto& p : loaded_plugins_)
    if (p == source) return;  // the same file twice is a no-op

  // RTLD_GLOBAL is not needed: a plugin talks to the host only through the registry it is given.
  void* handle = ::dlopen(source.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw std::runtime_error("plugin " + source + ": cannot load: " + ::dlerror());
  auto entry = reinterpret_cast<iif_plugin_entry_fn>(::dlsym(handle, "iif_plugin_entry"));
  if (!entry) {
    ::dlclose(handle);
    throw std::runtime_error("plugin " + source + ": no iif_plugin_entry symbol (was it built with IIF_PLUGIN?)");
  }
  Registry scratch;
  uint32_t abi = 0;
  try {
    abi = entry(IIF_ABI_VERSION, &scratch);
  } catch (const std::exception& e) {
    throw std::runtime_error("plugin " + source + ": registration failed: " + e.what());
  }
  if (abi != IIF_ABI_VERSION) {
    ::dlclose(handle);
    throw std::runtime_error("plugin " + source + ": built for iif ABI version " + std::to_string(abi) +
                             ", this host has ABI version " + std::to_string(IIF_ABI_VERSION) + "; rebuild the plugin");
  }
  // Check every id before adding any, so that a clash leaves the registry unchanged.
  for (const auto& [id, def] : scratch.nodes_)
    if (auto it = node_sources_.find(id); it != node_sources_.end())
      throw std::runtime_error("node id '" + id + "' is registered twice: by " + it->second + " and by " + source);
  for (const auto& [name, info] : scratch.types_)
    if (auto it = type_sources_.find(name); it != type_sources_.end() && it->second != "built-in")
      throw std::runtime_error("value type '" + name + "' is registered twice: by " + it->second + " and by " + source);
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
  for (const auto& p : all) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<fs::path> libs;
      for (const auto& e : fs::directory_iterator(p, ec))
        if (e.path().extension() == ".so") libs.push_back(e.path());
      std::sort(libs.begin(), libs.end());
      for (const auto& lib : libs) load_plugin(lib);
    } else {
      load_plugin(p);
    }
  }
}

}  // namespace iif
