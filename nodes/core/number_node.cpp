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

#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"

namespace iif {
namespace {

struct NumberOptions {
  double value = 0.0;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<NumberOptions>& number_params() {
  static const auto params =
      ParamBinder<NumberOptions>().param_float("value", &NumberOptions::value, std::nullopt, std::nullopt, "the number");
  return params;
}

NodeDef make_number_def() {
  NodeSchema s("core.number", 1, "The number `value` as a Number output: a constant to start a graph from.");
  s.output("out", "Number", "the parameter `value`");
  number_params().declare(s);
  auto run = [](NodeContext& ctx) { ctx.output("out", std::make_shared<Number>(number_params().fill(ctx).value)); };
  return NodeDef{std::move(s), run};
}

}  // namespace
}  // namespace iif

IIF_REGISTER_NODE(iif::make_number_def);
