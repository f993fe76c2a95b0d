// The node contract: identity, typed ports, a parameter schema, and a run function that is a
// pure function of (inputs, parameters, seed). See docs/plugins.md for a worked example.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "iif/value.h"

namespace iif {

enum class ParamType { Bool, Int, Float, String, Enum, Json };
const char* to_string(ParamType t);

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::Float;
  nlohmann::json default_value;  // null = required parameter (no default)
  std::optional<double> min, max;  // inclusive range, for Int and Float
  std::vector<std::string> choices;  // for Enum
  std::string doc;
};

struct PortSpec {
  std::string name;
  std::string type;  // registered value type name; "Any" accepts every type
  bool required = true;
  std::string doc;
};

struct NodeSchema {
  std::string id;   // stable dotted id, e.g. "fusion.affine_align"
  int version = 1;  // bump whenever the output for the same inputs changes (it is part of the cache key)
  std::string doc;  // one paragraph: what the node computes
  std::vector<PortSpec> inputs, outputs;
  std::vector<ParamSpec> params;

  NodeSchema(std::string id_, int version_, std::string doc_)
      : id(std::move(id_)), version(version_), doc(std::move(doc_)) {}

  // Builder, so that a node file's schema reads like a declaration.
  NodeSchema& input(std::string name, std::string type, std::string doc_ = {});
  NodeSchema& optional_input(std::string name, std::string type, std::string doc_ = {});
  NodeSchema& output(std::string name, std::string type, std::string doc_ = {});
  NodeSchema& param_bool(std::string name, bool def, std::string doc_);
  NodeSchema& param_int(std::string name, int64_t def, std::optional<double> min, std::optional<double> max,
                        std::string doc_);
  NodeSchema& param_float(std::string name, double def, std::optional<double> min, std::optional<double> max,
                          std::string doc_);
  NodeSchema& param_string(std::string name, std::optional<std::string> def, std::string doc_);
  NodeSchema& param_enum(std::string name, std::string def, std::vector<std::string> choices, std::string doc_);
  NodeSchema& param_json(std::string name, nlohmann::json def, std::string doc_);

  const PortSpec* find_input(std::string_view name) const;
  const PortSpec* find_output(std::string_view name) const;
  const ParamSpec* find_param(std::string_view name) const;
  nlohmann::json to_json() const;
};

enum class LogLevel { Debug, Info, Warning, Error };

// Thrown by NodeContext::check_cancelled(); the executor turns it into a clean cancellation.
struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("cancelled") {}
};

// Thrown by a node for bad input; the executor prefixes the node id.
struct NodeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What a running node sees. Implemented by the executor (and for unit tests by run_node, testing.h).
class NodeContext {
 public:
  virtual ~NodeContext() = default;

  virtual const std::string& node_id() const = 0;  // the instance id in the graph
  virtual const NodeSchema& schema() const = 0;
  virtual const nlohmann::json& params() const = 0;  // validated, defaults filled in
  template <class T>
  T param(std::string_view name) const {
    return params().at(std::string(name)).template get<T>();
  }

  // Input by port name; nullptr when an optional input is not connected.
  virtual ValuePtr input(std::string_view port) const = 0;
  template <class T>
  std::shared_ptr<const T> input_as(std::string_view port) const {
    auto v = input(port);
    if (!v) return nullptr;
    auto t = std::dynamic_pointer_cast<const T>(v);
    if (!t)
      throw NodeError("input '" + std::string(port) + "' holds a " + v->type_name() + ", expected " +
                      T::kTypeName);
    return t;
  }
  template <class T>
  std::shared_ptr<const T> require(std::string_view port) const {
    auto t = input_as<T>(port);
    if (!t) throw NodeError("required input '" + std::string(port) + "' is not connected");
    return t;
  }

  virtual void output(std::string_view port, ValuePtr value) = 0;

  virtual uint64_t seed() const = 0;
  // fraction in [0, 1]; message optional ("epoch 3/10, loss 0.12").
  virtual void progress(double fraction, std::string_view message = {}) = 0;
  virtual bool cancelled() const = 0;
  void check_cancelled() const {
    if (cancelled()) throw Cancelled();
  }
  virtual void log(LogLevel level, std::string_view message) = 0;
  void info(std::string_view m) { log(LogLevel::Info, m); }
  void warn(std::string_view m) { log(LogLevel::Warning, m); }

  // The node had nothing to do for this input; it still sets its outputs (pass-through or trivial).
  virtual void skip(std::string_view reason) = 0;
  // A named number for the run report, published as "<node id>.<name>".
  virtual void metric(std::string_view name, double value) = 0;
};

using RunFn = std::function<void(NodeContext&)>;
// Optional: a fingerprint of what a node reads from outside the graph (files on disk), so that
// the cache key changes when those files change. Called with the validated parameters.
using FingerprintFn = std::function<Hash128(const nlohmann::json& params)>;

// Where the executor keeps a node's outputs between runs. Disk: memory and the on-disk store
// (the default). Memory: this process only, for outputs that are huge but cheap to recompute
// (scene loaders). None: never cached; the node runs whenever its outputs are needed.
enum class CachePolicy { Disk, Memory, None };
const char* to_string(CachePolicy p);

struct NodeDef {
  NodeSchema schema;
  RunFn run;
  FingerprintFn fingerprint = {};  // may be empty
  CachePolicy cache = CachePolicy::Disk;
};

}  // namespace iif
