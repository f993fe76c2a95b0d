// run_node: a NodeContext without a graph, for unit tests of single nodes (testing.h).
#include "iif/testing.h"

#include "iif/graph.h"
#include "iif/registry.h"

namespace iif::testing {
namespace {

class TestContext final : public NodeContext {
 public:
  TestContext(const NodeDef& def, nlohmann::json params, const std::map<std::string, ValuePtr>& inputs, uint64_t seed,
              std::string id, NodeRun& run)
      : def_(def), params_(std::move(params)), inputs_(inputs), seed_(seed), id_(std::move(id)), run_(run) {}
  const std::string& node_id() const override { return id_; }
  const NodeSchema& schema() const override { return def_.schema; }
  const nlohmann::json& params() const override { return params_; }
  ValuePtr input(std::string_view port) const override {
    if (!def_.schema.find_input(port)) throw NodeError("'" + std::string(port) + "' is not an input port of " + def_.schema.id);
    auto it = inputs_.find(std::string(port));
    return it == inputs_.end() ? nullptr : it->second;
  }
  void output(std::string_view port, ValuePtr value) override {
    const PortSpec* spec = def_.schema.find_output(port);
    if (!spec) throw NodeError("'" + std::string(port) + "' is not an output port of " + def_.schema.id);
    if (!value) throw NodeError("output '" + std::string(port) + "' set to null");
    if (spec->type != "Any" && value->type_name() != spec->type)
      throw NodeError("output '" + std::string(port) + "' is declared " + spec->type + " but the node produced a " +
                      value->type_name());
    run_.outputs[std::string(port)] = std::move(value);
  }
  uint64_t seed() const override { return seed_; }
  void progress(double fraction, std::string_view) override { run_.last_progress = fraction; }
  bool cancelled() const override { return false; }
  void log(LogLevel level, std::string_view m) override {
    run_.log.push_back(std::string(level >= LogLevel::Warning ? "warning: " : "info: ") + std::string(m));
  }
  void skip(std::string_view reason) override {
    run_.skipped = true;
    run_.skip_reason = reason;
  }
  void metric(std::string_view name, double v) override { run_.metrics[std::string(name)] = v; }

 private:
  const NodeDef& def_;
  nlohmann::json params_;
  const std::map<std::string, ValuePtr>& inputs_;
  uint64_t seed_;
  std::string id_;
  NodeRun& run_;
};

}  // namespace

NodeRun run_node(const NodeDef& def, const nlohmann::json& params, const std::map<std::string, ValuePtr>& inputs,
                 uint64_t seed, const std::string& node_id) {
  NodeRun run;
  for (const auto& in : def.schema.inputs)
    if (in.required && !inputs.count(in.name))
      throw std::runtime_error(def.schema.id + ": required input '" + in.name + "' not given");
  TestContext ctx(def, validate_params(def.schema, params), inputs, seed, node_id, run);
  def.run(ctx);
  for (const auto& out : def.schema.outputs)
    if (!run.outputs.count(out.name)) throw std::runtime_error(def.schema.id + " did not set its output '" + out.name + "'");
  return run;
}

const NodeDef& builtin_node(const std::string& type) {
  static const Registry registry = Registry::with_builtins();
  const NodeDef* d = registry.find_node(type);
  if (!d) throw std::runtime_error("node type '" + type + "' is not registered (is the test linked with the nodes?)");
  return *d;
}

}  // namespace iif::testing
