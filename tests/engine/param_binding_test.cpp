// ParamBinder (iif/param_binding.h): the schema it declares is what hand-written param_* calls
// give, defaults come from T{}, every field kind reads back, nested fields bind, range checks stay
// the engine's, and a value that does not fit its field is refused instead of wrapping.
#include "iif/param_binding.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "iif/graph.h"
#include "iif/testing.h"

namespace iif {
namespace {

enum class Mode { fast, exact };

struct Inner {
  float rate = 1e-2f;
  int steps = 4;
};

struct Options {
  bool enabled = true;
  int epochs = 3;
  size_t batch = 32768;
  int64_t offset = -5;
  uint64_t big = 7;
  double weight = 0.25;
  float scale = 1.3f;
  std::string name = "demo";
  std::string optimizer = "adam";
  Mode mode = Mode::exact;
  bool lazy = false;  // bound as an enum: "dense" | "lazy"
  Inner inner;
  Inner outer_inner;  // reached through an accessor
  int unbound = 42;   // not a parameter: keeps its default
};

ParamBinder<Options> make_binder() {
  ParamBinder<Options> b;
  b.param_bool("enabled", &Options::enabled, "on or off")
      .param_int("epochs", &Options::epochs, 1, 1000, "passes")
      .param_int("batch", &Options::batch, 1, 1LL << 30, "pixels per step")
      .param_int("offset", &Options::offset, std::nullopt, std::nullopt, "any integer")
      .param_int("big", &Options::big, 0, std::nullopt, "no maximum")
      .param_float("weight", &Options::weight, 0, 1e3, "a double")
      .param_float("scale", &Options::scale, 1.0, 4.0, "a float")
      .param_string("name", &Options::name, "a string")
      .param_enum("optimizer", &Options::optimizer, {"sgd", "adam"}, "string choices")
      .param_enum("mode", &Options::mode, {{"fast", Mode::fast}, {"exact", Mode::exact}}, "enum class choices")
      .param_enum("grid", &Options::lazy, {{"dense", false}, {"lazy", true}}, "bool choices")
      .param_float("inner_rate", field_path(&Options::inner, &Inner::rate), 0, 1e6, "nested by member chain")
      .param_int("inner_steps", [](Options& o) -> int& { return o.inner.steps; }, 0, 100, "nested by accessor")
      .param_int("outer_steps", field_path([](Options& o) -> Inner& { return o.outer_inner; }, &Inner::steps), 0, 100,
                 "accessor then member");
  return b;
}

// What a node that writes every default by hand declares.
NodeSchema hand_written() {
  NodeSchema s("test.bound", 1, "");
  s.param_bool("enabled", true, "on or off")
      .param_int("epochs", 3, 1, 1000, "passes")
      .param_int("batch", 32768, 1, 1LL << 30, "pixels per step")
      .param_int("offset", -5, std::nullopt, std::nullopt, "any integer")
      .param_int("big", 7, 0, std::nullopt, "no maximum")
      .param_float("weight", 0.25, 0, 1e3, "a double")
      .param_float("scale", 1.3, 1.0, 4.0, "a float")
      .param_string("name", "demo", "a string")
      .param_enum("optimizer", "adam", {"sgd", "adam"}, "string choices")
      .param_enum("mode", "exact", {"fast", "exact"}, "enum class choices")
      .param_enum("grid", "dense", {"dense", "lazy"}, "bool choices")
      .param_float("inner_rate", 1e-2, 0, 1e6, "nested by member chain")
      .param_int("inner_steps", 4, 0, 100, "nested by accessor")
      .param_int("outer_steps", 4, 0, 100, "accessor then member");
  return s;
}

// A node whose run fills Options from its parameters into *out.
NodeDef bound_node(const ParamBinder<Options>& b, Options* out) {
  NodeSchema s("test.bound", 1, "");
  b.declare(s);
  return NodeDef{std::move(s), [&b, out](NodeContext& ctx) { *out = b.fill(ctx); }};
}

TEST(ParamBinding, DeclaresWhatHandWrittenCallsDeclare) {
  const auto b = make_binder();
  NodeSchema s("test.bound", 1, "");
  b.declare(s);
  // The same JSON, default by default: float defaults read as written (1.3f -> 1.3, 1e-2f -> 0.01).
  EXPECT_EQ(s.to_json().dump(), hand_written().to_json().dump());
  EXPECT_EQ(s.find_param("inner_rate")->default_value.get<double>(), 0.01);
}

TEST(ParamBinding, DefaultsFillTheStructAsTBraces) {
  const auto b = make_binder();
  Options o;
  o.epochs = -1;
  testing::run_node(bound_node(b, &o));
  const Options d;
  EXPECT_EQ(o.enabled, d.enabled);
  EXPECT_EQ(o.epochs, d.epochs);
  EXPECT_EQ(o.batch, d.batch);
  EXPECT_EQ(o.offset, d.offset);
  EXPECT_EQ(o.weight, d.weight);
  EXPECT_EQ(o.scale, d.scale);  // 1.3 read back as a float is 1.3f again
  EXPECT_EQ(o.name, d.name);
  EXPECT_EQ(o.mode, d.mode);
  EXPECT_EQ(o.inner.rate, d.inner.rate);
  EXPECT_EQ(o.unbound, 42);
}

TEST(ParamBinding, EveryKindReadsBack) {
  const auto b = make_binder();
  Options o;
  testing::run_node(bound_node(b, &o), {{"enabled", false},
                                        {"epochs", 7},
                                        {"batch", 1 << 20},
                                        {"offset", -9000000000LL},
                                        {"big", 18000000000000000000ULL},
                                        {"weight", 2},
                                        {"scale", 2.5},
                                        {"name", "other"},
                                        {"optimizer", "sgd"},
                                        {"mode", "fast"},
                                        {"grid", "lazy"},
                                        {"inner_rate", 0.5},
                                        {"inner_steps", 9},
                                        {"outer_steps", 11}});
  EXPECT_FALSE(o.enabled);
  EXPECT_EQ(o.epochs, 7);
  EXPECT_EQ(o.batch, size_t(1) << 20);
  EXPECT_EQ(o.offset, -9000000000LL);
  EXPECT_EQ(o.big, 18000000000000000000ULL);
  EXPECT_EQ(o.weight, 2.0);
  EXPECT_EQ(o.scale, 2.5f);
  EXPECT_EQ(o.name, "other");
  EXPECT_EQ(o.optimizer, "sgd");
  EXPECT_EQ(o.mode, Mode::fast);
  EXPECT_TRUE(o.lazy);
  EXPECT_EQ(o.inner.rate, 0.5f);
  EXPECT_EQ(o.inner.steps, 9);
  EXPECT_EQ(o.outer_inner.steps, 11);
  EXPECT_EQ(o.outer_inner.rate, 1e-2f);
}

TEST(ParamBinding, OutOfRangeIsRefusedByTheEngineAsForHandWrittenSchemas) {
  const auto b = make_binder();
  Options o;
  auto message = [](const NodeDef& def, const nlohmann::json& params) {
    try {
      testing::run_node(def, params);
    } catch (const GraphValidationError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const NodeDef by_hand{hand_written(), [](NodeContext&) {}};
  for (const auto& bad : {nlohmann::json{{"epochs", -3}}, nlohmann::json{{"scale", 9.0}}, nlohmann::json{{"mode", "slow"}},
                          nlohmann::json{{"enabled", 1}}, nlohmann::json{{"nope", 1}}}) {
    const std::string got = message(bound_node(b, &o), bad);
    EXPECT_NE(got, "no error") << bad.dump();
    EXPECT_EQ(got, message(by_hand, bad)) << bad.dump();
  }
}

TEST(ParamBinding, AnIntegerThatDoesNotFitItsFieldIsRefused) {
  struct Narrow {
    int count = 1;
    uint8_t level = 2;
    float gain = 1;
  };
  ParamBinder<Narrow> b;
  b.param_int("count", &Narrow::count, std::nullopt, std::nullopt, "no range")
      .param_int("level", &Narrow::level, 0, std::nullopt, "no maximum")
      .param_float("gain", &Narrow::gain, std::nullopt, std::nullopt, "no range");
  NodeSchema s("test.narrow", 1, "");
  b.declare(s);
  Narrow n;
  const NodeDef def{s, [&](NodeContext& ctx) { n = b.fill(ctx); }};
  EXPECT_NO_THROW(testing::run_node(def, {{"count", -2147483648LL}, {"level", 255}}));
  EXPECT_EQ(n.count, std::numeric_limits<int>::min());
  EXPECT_EQ(n.level, 255);
  auto refusal = [&](const nlohmann::json& params) {
    try {
      testing::run_node(def, params);
    } catch (const NodeError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(refusal({{"count", 1LL << 40}}),
            "parameter 'count' = 1099511627776 does not fit the node's 32-bit signed integer field [-2147483648, 2147483647]");
  EXPECT_EQ(refusal({{"level", 256}}), "parameter 'level' = 256 does not fit the node's 8-bit unsigned integer field [0, 255]");
  EXPECT_EQ(refusal({{"gain", 1e300}}), "parameter 'gain' = 1e+300 does not fit the node's float field");
}

TEST(ParamBinding, JsonFieldsTakeTheValueAsGivenOrConverted) {
  struct WithJson {
    nlohmann::json raw = nlohmann::json::array({64, 128});  // the node checks its shape
    std::vector<int> spp{1, 2, 3};                            // converted with get<>
  };
  ParamBinder<WithJson> b;
  b.param_json("raw", &WithJson::raw, "any JSON").param_json("spp", &WithJson::spp, "integers");
  NodeSchema s("test.json", 1, "");
  b.declare(s);
  NodeSchema by_hand("test.json", 1, "");
  by_hand.param_json("raw", nlohmann::json::array({64, 128}), "any JSON")
      .param_json("spp", nlohmann::json::array({1, 2, 3}), "integers");
  EXPECT_EQ(s.to_json().dump(), by_hand.to_json().dump());
  WithJson w;
  const NodeDef def{s, [&](NodeContext& ctx) { w = b.fill(ctx); }};
  testing::run_node(def, {{"raw", {{"a", 1}}}, {"spp", {4, 5}}});
  EXPECT_EQ(w.raw, (nlohmann::json{{"a", 1}}));
  EXPECT_EQ(w.spp, (std::vector<int>{4, 5}));
  EXPECT_THROW(testing::run_node(def, {{"spp", "many"}}), NodeError);
}

TEST(ParamBinding, BindingMistakesThrowWhenTheBinderIsBuilt) {
  struct O {
    int n = 1;
    size_t size = 1;
    std::string pick = "c";
    bool flag = true;
  };
  ParamBinder<O> b;
  b.param_int("n", &O::n, 0, 10, "");
  EXPECT_THROW(b.param_int("n", &O::n, 0, 10, ""), std::logic_error);                 // bound twice
  EXPECT_THROW(b.param_int("size", &O::size, -1, 10, ""), std::logic_error);          // -1 in a size_t
  EXPECT_THROW(b.param_int("n2", &O::n, 0, 1LL << 40, ""), std::logic_error);         // 2^40 in an int
  EXPECT_THROW(b.param_enum("pick", &O::pick, {"a", "b"}, ""), std::logic_error);     // default not a choice
  EXPECT_THROW(b.param_enum("flag", &O::flag, {{"off", false}}, ""), std::logic_error);
  NodeSchema s("test.twice", 1, "");
  s.param_int("n", 0, std::nullopt, std::nullopt, "declared by hand too");
  EXPECT_THROW(b.declare(s), std::logic_error);
}

}  // namespace
}  // namespace iif
