// The entry point of the example plugin: IIF_PLUGIN once per library, here and nowhere else.
#include <iif/plugin.h>

#include "example_nodes.h"

IIF_PLUGIN(registry) {
  example::add_scale_node(registry);
  example::add_albedo_tint_node(registry);
  example::add_emitter_power_node(registry);
}
