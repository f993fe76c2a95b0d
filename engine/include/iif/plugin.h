// The plugin entry point. A plugin is a shared library that defines, once:
//
//   #include <iif/plugin.h>
//   IIF_PLUGIN(registry) {
//     registry.add_node(make_my_node());
//   }
//
// IIF_PLUGIN exports two C functions. iif_plugin_build_info() returns what the plugin was
// compiled with (build_info.h); the host reads it first and refuses, naming the file and both
// versions, a plugin built for another ABI, SDK major.minor, nlohmann-json, or C++ standard
// library, before any of the plugin's C++ code runs. Then the host calls
// iif_plugin_entry(host_abi, &registry); a plugin built against another ABI returns its own ABI
// version without registering anything (the only check of plugins older than ABI 2).
#pragma once
#include <cstdint>

#include "iif/build_info.h"
#include "iif/registry.h"

extern "C" {
using iif_plugin_entry_fn = uint32_t (*)(uint32_t host_abi, iif::Registry* registry);
}

#define IIF_PLUGIN(registry_name)                                                                  \
  extern "C" __attribute__((visibility("default"))) const iif_build_info* iif_plugin_build_info() { \
    static const iif_build_info info = ::iif::this_build_info();                                   \
    return &info;                                                                                  \
  }                                                                                                \
  static void iif_plugin_body(::iif::Registry& registry_name);                                     \
  extern "C" __attribute__((visibility("default"))) uint32_t iif_plugin_entry(uint32_t host_abi,   \
                                                                                ::iif::Registry* r) { \
    if (host_abi != IIF_ABI_VERSION || !r) return IIF_ABI_VERSION;                                 \
    iif_plugin_body(*r);                                                                           \
    return IIF_ABI_VERSION;                                                                        \
  }                                                                                                \
  static void iif_plugin_body(::iif::Registry& registry_name)
