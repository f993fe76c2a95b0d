// A well-formed test plugin: one node, plugin.add_one (x + 1).
#include <iif/plugin.h>
#include <iif/values.h>

IIF_PLUGIN(registry) {
  registry.add_node({iif::NodeSchema("plugin.add_one", 1, "x + 1").input("x", "Number").output("out", "Number"),
                     [](iif::NodeContext& ctx) {
                       ctx.output("out", std::make_shared<iif::Number>(ctx.require<iif::Number>("x")->value + 1));
                     }});
}
