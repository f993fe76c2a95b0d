/* example.scale: multiply a Number or a Tensor by a factor.

An example plugin node, written against the iif SDK only (docs/plugins.md).

Inputs:
  x (Any, optional): a Number or a Tensor. When not connected, the node scales the parameter
                     `value` instead, so a graph can start from this node.
Outputs:
  out (Any): x * factor, of the same type as x (a Number when x is not connected).
Parameters:
  factor (float, default 2): the multiplier.
  value (float, default 1): the number scaled when x is not connected.
Metrics:
  sum: the sum of the output's elements.
*/
#include <iif/values.h>

#include <memory>
#include <optional>
#include <vector>

#include "example_nodes.h"

namespace {

iif::NodeDef make_scale_node() {
  iif::NodeSchema schema("example.scale", 1, "Multiplies a Number or a Tensor by `factor` (an example plugin).");
  schema.optional_input("x", "Any", "a Number or a Tensor; when unconnected, the parameter `value` is scaled")
      .output("out", "Any", "x * factor, of x's type")
      .param_float("factor", 2.0, std::nullopt, std::nullopt, "the multiplier")
      .param_float("value", 1.0, std::nullopt, std::nullopt, "the number scaled when x is not connected");
  auto run = [](iif::NodeContext& ctx) {
    const double factor = ctx.param<double>("factor");
    iif::ValuePtr x = ctx.input("x");
    if (!x) {
      double v = ctx.param<double>("value") * factor;
      ctx.metric("sum", v);
      ctx.output("out", std::make_shared<iif::Number>(v));
    } else if (auto n = std::dynamic_pointer_cast<const iif::Number>(x)) {
      ctx.metric("sum", n->value * factor);
      ctx.output("out", std::make_shared<iif::Number>(n->value * factor));
    } else if (auto t = std::dynamic_pointer_cast<const iif::Tensor>(x)) {
      std::vector<float> data(t->data.size());
      double sum = 0;
      for (size_t i = 0; i < data.size(); ++i) {
        data[i] = static_cast<float>(t->data[i] * factor);
        sum += data[i];
      }
      ctx.metric("sum", sum);
      ctx.output("out", std::make_shared<iif::Tensor>(t->shape, std::move(data)));
    } else {
      throw iif::NodeError("input 'x' holds a " + x->type_name() + "; example.scale takes a Number or a Tensor");
    }
  };
  return {std::move(schema), run};
}

}  // namespace

void example::add_scale_node(iif::Registry& registry) { registry.add_node(make_scale_node()); }
