// Generic value types: serialisation round trips, content hashes, and strict decoding.
#include "iif/values.h"

#include <gtest/gtest.h>

#include "iif/registry.h"
#include "iif/testing.h"
#include "test_nodes.h"

namespace iif {
namespace {

template <class T>
std::shared_ptr<const T> round_trip(const T& v) {
  Writer w;
  v.serialize(w);
  Reader r(w.buffer());
  auto out = T::deserialize(r);
  EXPECT_TRUE(r.at_end());
  return out;
}

TEST(Values, RoundTripsAndHashes) {
  Tensor t({2, 3}, {1, 2, 3, 4, 5, 6});
  auto t2 = round_trip(t);
  EXPECT_EQ(t2->shape, t.shape);
  EXPECT_EQ(t2->data, t.data);
  EXPECT_EQ(t2->content_hash(), t.content_hash());
  EXPECT_NE(Tensor({3, 2}, {1, 2, 3, 4, 5, 6}).content_hash(), t.content_hash());
  EXPECT_EQ(round_trip(Json(nlohmann::json{{"b", 1}, {"a", 2}}))->value["a"], 2);
  EXPECT_EQ(round_trip(Text("héllo"))->value, "héllo");
  EXPECT_NE(Number(1).content_hash(), Text("1").content_hash());
  FileSet fs({{"a/b.txt", {1, 2}}});
  EXPECT_EQ(round_trip(fs)->files[0].path, "a/b.txt");
}

TEST(Values, RejectsBadData) {
  EXPECT_THROW(Tensor({2, 2}, {1, 2, 3}), std::invalid_argument);
  EXPECT_THROW(FileSet(std::vector<FileSet::File>{{"../x", {}}}), std::invalid_argument);
  Writer w;
  w.pod<uint64_t>(1ull << 40);  // a length far past the buffer
  Reader r(w.buffer());
  EXPECT_THROW(Tensor::deserialize(r), FormatError);
}

TEST(Values, BuiltinTypesAreRegistered) {
  Registry r = Registry::with_builtins();
  for (const char* name : {"Number", "Text", "Json", "Tensor", "FileSet"}) EXPECT_TRUE(r.find_type(name)) << name;
}

TEST(RunNode, RunsASingleNodeWithDefaults) {
  Registry r = testing::test_registry();
  auto run = testing::run_node(*r.find_node("test.scale"), {{"factor", 3}}, {{"x", std::make_shared<Number>(2)}});
  EXPECT_EQ(run.output_as<Number>("out")->value, 6.0);
  EXPECT_EQ(run.metrics.at("value"), 6.0);
  EXPECT_THROW(testing::run_node(*r.find_node("test.scale"), {{"factor", "x"}}, {{"x", std::make_shared<Number>(2)}}),
               std::exception);
  EXPECT_THROW(testing::run_node(*r.find_node("test.scale")), std::runtime_error);  // missing input
  // builtin_node: the engine alone registers no node types, so any lookup names the type.
  try {
    testing::builtin_node("no.such_node");
    ADD_FAILURE() << "builtin_node found an unregistered type";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no.such_node"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace iif
