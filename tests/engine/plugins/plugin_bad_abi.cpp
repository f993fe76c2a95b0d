// A plugin built against another ABI version: it registers nothing and returns its own version.
#include <cstdint>

#include <iif/registry.h>

extern "C" __attribute__((visibility("default"))) uint32_t iif_plugin_entry(uint32_t, iif::Registry*) { return 99; }
