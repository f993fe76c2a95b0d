// Running one node outside a graph, for node unit tests:
//
//   auto r = iif::testing::run_node(make_my_node(), {{"epochs", 2}}, {{"scene", scene}});
//   auto r = iif::testing::run_node(iif::testing::builtin_node("ipt.lighting"), ...);  // a registered one
//   auto out = r.output_as<MaterialField>("field");
//
// Parameters are validated and completed with defaults exactly as in a graph; the node sees a
// context that records outputs, metrics, skip, progress and log lines.
#pragma once
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "iif/node.h"

namespace iif::testing {

struct NodeRun {
  std::map<std::string, ValuePtr> outputs;
  std::map<std::string, double> metrics;
  bool skipped = false;
  std::string skip_reason;
  std::vector<std::string> log;  // "warning: ...", "info: ..."
  double last_progress = 0;

  template <class T>
  std::shared_ptr<const T> output_as(const std::string& port) const {
    auto it = outputs.find(port);
    if (it == outputs.end()) throw std::runtime_error("node did not set output '" + port + "'");
    auto t = std::dynamic_pointer_cast<const T>(it->second);
    if (!t) throw std::runtime_error("output '" + port + "' holds a " + it->second->type_name());
    return t;
  }
};

// Throws what the node throws, GraphValidationError for bad parameters, and std::runtime_error
// when a declared output is not set or has the wrong type.
NodeRun run_node(const NodeDef& def, const nlohmann::json& params = nlohmann::json::object(),
                 const std::map<std::string, ValuePtr>& inputs = {}, uint64_t seed = 0,
                 const std::string& node_id = "node");

// The registered built-in node of that type (Registry::with_builtins(), built once per
// process). Throws std::runtime_error naming the type when it is not registered (the test
// forgot to link the nodes).
const NodeDef& builtin_node(const std::string& type);

}  // namespace iif::testing
