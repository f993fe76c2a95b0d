// The nodes of the example plugin; example_plugin.cpp registers them all.
#pragma once
#include <iif/registry.h>

namespace example {
void add_scale_node(iif::Registry& registry);          // example_scale.cpp (SDK values only)
void add_albedo_tint_node(iif::Registry& registry);    // example_albedo_tint.cpp (the domain component)
void add_emitter_power_node(iif::Registry& registry);  // example_emitter_power.cpp (the domain component)
}  // namespace example
