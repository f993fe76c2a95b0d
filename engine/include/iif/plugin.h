// The plugin entry point. A plugin is a shared library that defines, once:
//
//   #include <iif/plugin.h>
//   IIF_PLUGIN(registry) {
//     registry.add_node(make_my_node());
//   }
//
// The host calls iif_plugin_entry(host_abi, &registry). A plugin built against another ABI
// returns its own ABI version without registering anything; the host refuses it, naming both.
#pragma once
#include <cstdint>

#include "iif/registry.h"

#define IIF_ABI_VERSION 1u

extern "C" {
using iif_plugin_entry_fn = uint32_t (*)(uint32_t host_abi, iif::Registry* registry);
}

#define IIF_PLUGIN(registry_name)                                                                  \
  static void iif_plugin_body(::iif::Registry& registry_name);                                     \
  extern "C" __attribute__((visibility("default"))) uint32_t iif_plugin_entry(uint32_t host_abi,   \
                                                                                ::iif::Registry* r) { \
    if (host_abi != IIF_ABI_VERSION) return IIF_ABI_VERSION;                                       \
    iif_plugin_body(*r);                                                                           \
    return IIF_ABI_VERSION;                                                                        \
  }                                                                                                \
  static void iif_plugin_body(::iif::Registry& registry_name)
