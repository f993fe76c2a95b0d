// A well-formed test plugin: plugin.add_one (x + 1), plugin.const (a number), plugin.fail (throws).
// The CLI tests run graphs of these through the real `iif` program.
#include <iif/plugin.h>
#include <iif/values.h>

IIF_PLUGIN(registry) {
  registry.add_node({iif::NodeSchema("plugin.add_one", 1, "x + 1").input("x", "Number").output("out", "Number"),
                     [](iif::NodeContext& ctx) {
                       double v = ctx.require<iif::Number>("x")->value + 1;
                       ctx.metric("value", v);
                       ctx.output("out", std::make_shared<iif::Number>(v));
                     }});
  registry.add_node({iif::NodeSchema("plugin.const", 1, "the number `value`")
                         .output("out", "Number")
                         .param_float("value", 0.0, std::nullopt, std::nullopt, "the number"),
                     [](iif::NodeContext& ctx) {
                       ctx.output("out", std::make_shared<iif::Number>(ctx.param<double>("value")));
                     }});
  registry.add_node({iif::NodeSchema("plugin.fail", 1, "throws").optional_input("x", "Any").output("out", "Number"),
                     [](iif::NodeContext&) { throw iif::NodeError("file missing.exr does not exist"); }});
}
