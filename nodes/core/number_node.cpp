// core.number — a constant: the parameter `value` as a Number output.
//
// A graph needs a node to start from; Numbers otherwise only come out of other nodes (metrics
// are not values) or plugins. With it a graph can feed a Number input a constant, and a sweep
// can vary that constant like any parameter (`--set k.value=3`).
//
// Outputs
//   out     Number: `value`
// Parameters
//   value   float, default 0
#include <memory>
#include <optional>

#include "iif/registry.h"
#include "iif/values.h"

namespace iif {
namespace {

NodeDef make_number_def() {
  NodeSchema s("core.number", 1, "The number `value` as a Number output: a constant to start a graph from.");
  s.output("out", "Number", "the parameter `value`")
      .param_float("value", 0.0, std::nullopt, std::nullopt, "the number");
  auto run = [](NodeContext& ctx) { ctx.output("out", std::make_shared<Number>(ctx.param<double>("value"))); };
  return NodeDef{std::move(s), run};
}

}  // namespace
}  // namespace iif

IIF_REGISTER_NODE(iif::make_number_def);
