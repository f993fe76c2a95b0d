// Parameters declared once: each parameter of a node is bound to a field of the node's options
// struct. The binding declares the schema entry (name, kind, range or choices, doc) with the
// field's value in a default-constructed struct as its default, and reads the validated value
// back into that field. Written by hand, a parameter appears three times (the schema's default,
// the struct's default, a read by string with a narrowing cast) and the copies drift apart.
//
//   struct BlurOptions {
//     double sigma = 1.5;
//     int taps = 9;
//   };
//   const iif::ParamBinder<BlurOptions>& blur_params() {  // built once, used by schema and run
//     static const auto b = iif::ParamBinder<BlurOptions>()
//                               .param_float("sigma", &BlurOptions::sigma, 0, 100, "in pixels")
//                               .param_int("taps", &BlurOptions::taps, 1, 99, "kernel width");
//     return b;
//   }
//   blur_params().declare(schema);              // in the make function: param_float("sigma", 1.5, ...)
//   BlurOptions o = blur_params().fill(ctx);    // in run: every bound field set from the graph
//
// The builders mirror NodeSchema's param_* with the default replaced by the field, so the
// declared entries are exactly what the hand-written calls gave (same order, same JSON). A field
// is a member pointer, an accessor (a callable taking T& and returning a reference to the field),
// or a chain of them, field_path(&Options::fit, &FitOptions::learning_rate), for nested structs.
//
// Validation stays the engine's: the graph loader checks kinds, ranges and choices before a node
// runs. fill checks only what the schema cannot say: that an integer fits the field's type (an
// int field of a parameter with no maximum), that a double fits a float field, and that a
// param_json value converts to its field (unless the field is nlohmann::json itself). Mistakes in
// the binding itself (a name bound twice, a default outside the choices, a range the field's
// type cannot hold) throw std::logic_error when the binder is built, i.e. when the program
// registers its nodes. docs/plugins.md, "Parameters declared once".
#pragma once
#include <charconv>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "iif/node.h"

namespace iif {

namespace param_binding_detail {

template <class Object, class Step, class... Rest>
decltype(auto) walk(Object& object, const Step& step, const Rest&... rest) {
  if constexpr (sizeof...(Rest) == 0)
    return std::invoke(step, object);
  else
    return walk(std::invoke(step, object), rest...);
}

template <class V>
inline constexpr bool is_integer_field = std::is_integral_v<V> && !std::is_same_v<V, bool>;

// What a float field's default is declared as: the double that prints like the float (1e-2f ->
// 0.01, not 0.009999999776...), so the schema, docs/nodes.md and cache keys show the number the
// source says, as a hand-written param_float("lr", 1e-2, ...) did.
inline double declared_default(double d) { return d; }
inline double declared_default(float f) {
  char text[64];
  const auto printed = std::to_chars(text, text + sizeof text, f);  // shortest text that reads back as f
  double d = f;
  std::from_chars(text, printed.ptr, d);
  return d;
}

inline std::string integer_type_name(bool is_signed, size_t bytes) {
  return std::to_string(8 * bytes) + "-bit " + (is_signed ? "signed" : "unsigned") + " integer";
}

// The validated value of `name` (the engine fills in defaults, so it is always there when the
// binder's entries were declared into the node's schema).
inline const nlohmann::json& value_of(const nlohmann::json& params, const std::string& name) {
  auto it = params.find(name);
  if (it == params.end())
    throw NodeError("parameter '" + name + "' is bound but not in the node's parameters (declare the binder into the schema)");
  return *it;
}

template <class V>
V read_integer(const nlohmann::json& j, const std::string& name) {
  // A large unsigned value is stored as unsigned JSON; reading it as int64 would wrap.
  const bool fits = j.is_number_unsigned() ? std::in_range<V>(j.get<uint64_t>()) : std::in_range<V>(j.get<int64_t>());
  if (!fits)
    throw NodeError("parameter '" + name + "' = " + j.dump() + " does not fit the node's " +
                    integer_type_name(std::is_signed_v<V>, sizeof(V)) + " field [" +
                    std::to_string(std::numeric_limits<V>::min()) + ", " + std::to_string(std::numeric_limits<V>::max()) + "]");
  return j.is_number_unsigned() ? V(j.get<uint64_t>()) : V(j.get<int64_t>());
}

template <class V>
V read_floating(const nlohmann::json& j, const std::string& name) {
  const double d = j.get<double>();
  if constexpr (std::is_same_v<V, float>) {
    if (std::isfinite(d) && std::abs(d) > double(std::numeric_limits<float>::max()))
      throw NodeError("parameter '" + name + "' = " + j.dump() + " does not fit the node's float field");
  }
  return V(d);
}

}  // namespace param_binding_detail

// A field reached through members or accessors, in order: field_path(&A::b, &B::c) applied to an
// A `a` is a.b.c (a reference, so the binder can write it).
template <class... Steps>
auto field_path(Steps... steps) {
  static_assert(sizeof...(Steps) > 0, "field_path needs at least one member or accessor");
  return [=](auto& object) -> decltype(auto) { return param_binding_detail::walk(object, steps...); };
}

// Choices of a param_enum: names for a std::string field, (name, value) pairs for any other
// field (an enum class, a bool), in the order the schema lists them.
template <class V>
using EnumChoices =
    std::conditional_t<std::is_same_v<V, std::string>, std::vector<std::string>, std::vector<std::pair<std::string, V>>>;

template <class T>
class ParamBinder {
 public:
  // The type of the field that `Field` reaches in a T.
  template <class Field>
  using FieldType = std::remove_cvref_t<std::invoke_result_t<const Field&, T&>>;

  ParamBinder& param_bool(std::string name, auto field, std::string doc) {
    using V = FieldType<decltype(field)>;
    static_assert(std::is_same_v<V, bool>, "param_bool binds a bool field");
    start(name).param_bool(name, default_of(field), std::move(doc));
    return reader(std::move(name), field, [](const nlohmann::json& j, const std::string&) { return j.get<bool>(); });
  }

  // An integer field of any width or signedness. A finite bound the field cannot hold is a
  // binding mistake (logic_error); with no bound, fill rejects a value that does not fit.
  ParamBinder& param_int(std::string name, auto field, std::optional<double> min, std::optional<double> max,
                         std::string doc) {
    using V = FieldType<decltype(field)>;
    static_assert(param_binding_detail::is_integer_field<V>, "param_int binds an integer field (not bool)");
    const V def = default_of(field);
    if (!std::in_range<int64_t>(def)) throw std::logic_error("parameter '" + name + "': the field's default does not fit int64");
    for (const auto& bound : {min, max})
      if (bound && (*bound < double(std::numeric_limits<V>::min()) || *bound > double(std::numeric_limits<V>::max())))
        throw std::logic_error("parameter '" + name + "': bound " + std::to_string(*bound) + " is outside its " +
                               param_binding_detail::integer_type_name(std::is_signed_v<V>, sizeof(V)) + " field");
    start(name).param_int(name, int64_t(def), min, max, std::move(doc));
    return reader(std::move(name), field, &param_binding_detail::read_integer<V>);
  }

  // A double or float field; a float field's default is declared as it is written (declared_default).
  ParamBinder& param_float(std::string name, auto field, std::optional<double> min, std::optional<double> max,
                           std::string doc) {
    using V = FieldType<decltype(field)>;
    static_assert(std::is_same_v<V, double> || std::is_same_v<V, float>, "param_float binds a double or float field");
    start(name).param_float(name, param_binding_detail::declared_default(default_of(field)), min, max, std::move(doc));
    return reader(std::move(name), field, &param_binding_detail::read_floating<V>);
  }

  ParamBinder& param_string(std::string name, auto field, std::string doc) {
    using V = FieldType<decltype(field)>;
    static_assert(std::is_same_v<V, std::string>, "param_string binds a std::string field");
    start(name).param_string(name, default_of(field), std::move(doc));
    return reader(std::move(name), field, [](const nlohmann::json& j, const std::string&) { return j.get<std::string>(); });
  }

  // A std::string field takes the names; any other field (enum class, bool, int) takes (name,
  // value) pairs, and its default is the name of the pair that holds the field's default.
  template <class Field>
  ParamBinder& param_enum(std::string name, Field field, EnumChoices<FieldType<Field>> choices, std::string doc) {
    using V = FieldType<Field>;
    const V def = default_of(field);
    std::vector<std::string> names;
    std::optional<std::string> def_name;
    for (const auto& c : choices) {
      if constexpr (std::is_same_v<V, std::string>) {
        names.push_back(c);
        if (c == def) def_name = c;
      } else {
        names.push_back(c.first);
        if (!def_name && c.second == def) def_name = c.first;
      }
    }
    if (!def_name) throw std::logic_error("parameter '" + name + "': the field's default is none of the choices");
    start(name).param_enum(name, *def_name, std::move(names), std::move(doc));
    return reader(std::move(name), field, [choices = std::move(choices)](const nlohmann::json& j, const std::string& n) -> V {
      const auto text = j.get<std::string>();
      if constexpr (std::is_same_v<V, std::string>) {
        return text;  // the engine accepted it, so it is one of the choices
      } else {
        for (const auto& c : choices)
          if (c.first == text) return c.second;
        throw NodeError("parameter '" + n + "' = \"" + text + "\" is none of its choices");
      }
    });
  }

  // Any JSON as given (not validated by the engine): a nlohmann::json field takes it as is (the
  // node checks its shape), another field is converted with get<V>(), a mismatch a NodeError.
  ParamBinder& param_json(std::string name, auto field, std::string doc) {
    using V = FieldType<decltype(field)>;
    start(name).param_json(name, nlohmann::json(default_of(field)), std::move(doc));
    return reader(std::move(name), field, [](const nlohmann::json& j, const std::string& n) -> V {
      if constexpr (std::is_same_v<V, nlohmann::json>) {
        return j;
      } else {
        try {
          return j.get<V>();
        } catch (const nlohmann::json::exception& e) {
          throw NodeError("parameter '" + n + "' = " + j.dump() + ": " + e.what());
        }
      }
    });
  }

  // Appends the bound entries, in binding order, to the schema; returns it for chaining.
  NodeSchema& declare(NodeSchema& schema) const {
    for (const auto& p : declared_.params) {
      if (schema.find_param(p.name)) throw std::logic_error("parameter '" + p.name + "' is declared twice in " + schema.id);
      schema.params.push_back(p);
    }
    return schema;
  }

  // A T{} with every bound field set from the validated parameters (ctx.params()); fields that
  // are not bound keep their defaults (e.g. a seed the node sets from ctx.seed()).
  T fill(const nlohmann::json& params) const {
    T out{};
    for (const auto& read : readers_) read(params, out);
    return out;
  }
  T fill(const NodeContext& ctx) const { return fill(ctx.params()); }

  // The entries declare() appends, for tests and tools.
  const std::vector<ParamSpec>& params() const { return declared_.params; }

 private:
  template <class Field>
  FieldType<Field> default_of(const Field& field) {
    static_assert(std::is_lvalue_reference_v<std::invoke_result_t<const Field&, T&>>,
                  "a bound field must be a member pointer or an accessor returning a reference");
    return std::invoke(field, defaults_);
  }

  NodeSchema& start(const std::string& name) {
    if (declared_.find_param(name)) throw std::logic_error("parameter '" + name + "' is bound twice");
    return declared_;
  }

  template <class Field, class Read>
  ParamBinder& reader(std::string name, Field field, Read read) {
    readers_.push_back([name = std::move(name), field, read](const nlohmann::json& params, T& out) {
      std::invoke(field, out) = read(param_binding_detail::value_of(params, name), name);
    });
    return *this;
  }

  T defaults_{};                    // where every declared default comes from
  NodeSchema declared_{"", 0, ""};  // built by NodeSchema's own builders, so entries are identical
  std::vector<std::function<void(const nlohmann::json&, T&)>> readers_;  // one per entry, same order
};

}  // namespace iif
