// A second library that registers the same node id as plugin_good: the host must refuse it.
#include <iif/plugin.h>
#include <iif/values.h>

IIF_PLUGIN(registry) {
  registry.add_node({iif::NodeSchema("plugin.add_one", 1, "x + 1, again").input("x", "Number").output("out", "Number"),
                     [](iif::NodeContext& ctx) { ctx.output("out", ctx.input("x")); }});
}
