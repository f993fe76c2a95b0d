#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "iif/testing.h"
#include "iif/values.h"
#include "ipt/values.h"
#include "scene/scene.h"

namespace iif {
namespace {

// Two objects: "panel" (triangles 0, 1 of a unit square) and "wall" (triangle 2).
std::shared_ptr<Scene> two_object_scene() {
  auto s = std::make_shared<Scene>();
  s->mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  s->mesh.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}};
  s->mesh.object_id = {0, 0, 1};
  s->mesh.object_names = {"panel", "wall"};
  return s;
}

std::shared_ptr<ipt::EmitterSet> emitters(std::vector<uint32_t> tris, std::vector<Vec3f> le) {
  auto e = std::make_shared<ipt::EmitterSet>();
  e->emitters.triangles = std::move(tris);
  e->emitters.radiance = std::move(le);
  return e;
}

TEST(EmittersEval, PublishesPerObjectRatiosAndTheTable) {
  auto scene = two_object_scene();
  // The panel solved twice too bright on one half only: power ratio (2 + 1) / 2 = 1.5.
  auto solved = emitters({0, 1}, {{4, 4, 4}, {2, 2, 2}});
  auto truth = emitters({0, 1}, {{2, 2, 2}, {2, 2, 2}});
  auto run = testing::run_node(testing::builtin_node("eval.emitters"), {},
                               {{"scene", scene}, {"emitters", solved}, {"reference", truth}});
  EXPECT_NEAR(run.metrics.at("power_ratio_panel"), 1.5, 1e-9);
  EXPECT_NEAR(run.metrics.at("emitter_power_ratio"), 1.5, 1e-9);
  EXPECT_NEAR(run.metrics.at("emitter_area_recall"), 1.0, 1e-12);
  EXPECT_NEAR(run.metrics.at("emitter_worst_power_factor"), 1.5, 1e-9);
  EXPECT_EQ(run.metrics.count("power_ratio_wall"), 0u);  // emits in neither set
  auto table = run.output_as<Json>("metrics")->value;
  ASSERT_EQ(table.at("objects").size(), 1u);
  EXPECT_EQ(table["objects"][0]["name"], "panel");
  EXPECT_NEAR(table["objects"][0]["power_ratio"][1].get<double>(), 1.5, 1e-9);
}

TEST(EmittersEval, SpuriousObjectIsCountedAndItsRatioIsNull) {
  auto scene = two_object_scene();
  auto run = testing::run_node(testing::builtin_node("eval.emitters"), {},
                               {{"scene", scene}, {"emitters", emitters({0, 2}, {{1, 1, 1}, {1, 1, 1}})},
                                {"reference", emitters({0}, {{1, 1, 1}})}});
  EXPECT_EQ(run.metrics.at("emitter_objects_spurious"), 1.0);
  auto objects = run.output_as<Json>("metrics")->value.at("objects");
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_TRUE(objects[1]["luminance_ratio"].is_null());
}

TEST(EmittersEval, AnotherScenesEmittersAreANodeError) {
  auto scene = two_object_scene();
  EXPECT_THROW(testing::run_node(testing::builtin_node("eval.emitters"), {},
                                 {{"scene", scene}, {"emitters", emitters({7}, {{1, 1, 1}})},
                                  {"reference", emitters({0}, {{1, 1, 1}})}}),
               NodeError);
}

// eval.emitters_file reads what export.json writes (and the truth files share its entries).
std::string write_file(const std::string& name, const std::string& text) {
  auto path = std::filesystem::temp_directory_path() / ("iif_emitters_file_" + name + ".json");
  std::ofstream(path) << text;
  return path.string();
}

TEST(EmittersFile, ReadsTrianglesAndRadianceAndFeedsTheEvaluation) {
  auto scene = two_object_scene();
  const auto path = write_file("ok", R"({"emitters": [{"triangle": 0, "object": 0, "radiance": [4, 4, 4], "area": 0.5},
                                                        {"triangle": 1, "radiance": [2, 2, 2]}]})");
  auto read = testing::run_node(testing::builtin_node("eval.emitters_file"), {{"path", path}}, {{"scene", scene}});
  auto set = read.output_as<ipt::EmitterSet>("emitters");
  ASSERT_EQ(set->emitters.triangles, (std::vector<uint32_t>{0, 1}));
  EXPECT_EQ(set->emitters.radiance[0][1], 4.0f);
  EXPECT_EQ(set->emitters.radiance[1][2], 2.0f);
  auto eval = testing::run_node(testing::builtin_node("eval.emitters"), {},
                                {{"scene", scene}, {"emitters", set}, {"reference", emitters({0, 1}, {{2, 2, 2}, {2, 2, 2}})}});
  EXPECT_NEAR(eval.metrics.at("power_ratio_panel"), 1.5, 1e-9);
}

TEST(EmittersFile, BadEntriesNameTheFileAndTheJsonPath) {
  auto scene = two_object_scene();
  auto error_of = [&](const std::string& text) {
    try {
      testing::run_node(testing::builtin_node("eval.emitters_file"), {{"path", write_file("bad", text)}}, {{"scene", scene}});
    } catch (const NodeError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of(R"({"emitters": [{"triangle": 9, "radiance": [1, 1, 1]}]})").find("$.emitters[0].triangle: 9 is outside"), std::string::npos);
  EXPECT_NE(error_of(R"({"emitters": [{"triangle": 0, "radiance": [1, -1, 1]}]})").find("$.emitters[0].radiance[1]"), std::string::npos);
  EXPECT_NE(error_of(R"({"lights": []})").find("$.emitters: expected an array"), std::string::npos);
  EXPECT_NE(error_of("not json").find("iif_emitters_file_bad.json: not valid JSON"), std::string::npos);
  EXPECT_THROW(testing::run_node(testing::builtin_node("eval.emitters_file"), {{"path", "/nonexistent/emitters.json"}},
                                 {{"scene", scene}}),
               NodeError);
}

TEST(EmittersEval, ReferenceFromAFileAndASkipWithoutOne) {
  auto scene = two_object_scene();
  auto solved = emitters({0, 1}, {{1, 1, 1}, {1, 1, 1}});  // half the truth: factor 2
  const auto truth = write_file("truth", R"({"emitters": [{"triangle": 0, "radiance": [2, 2, 2]},
                                                           {"triangle": 1, "radiance": [2, 2, 2]}]})");
  auto run = testing::run_node(testing::builtin_node("eval.emitters"), {{"reference_file", truth}},
                               {{"scene", scene}, {"emitters", solved}});
  EXPECT_FALSE(run.skipped);
  EXPECT_NEAR(run.metrics.at("power_ratio_panel"), 0.5, 1e-9);
  EXPECT_NEAR(run.metrics.at("emitter_worst_power_factor"), 2.0, 1e-9);

  auto none = testing::run_node(testing::builtin_node("eval.emitters"), {{"reference_file", "/nonexistent/truth/emitters.json"}},
                                {{"scene", scene}, {"emitters", solved}});
  EXPECT_TRUE(none.skipped);
  EXPECT_NE(none.skip_reason.find("/nonexistent/truth/emitters.json does not exist"), std::string::npos);
  EXPECT_TRUE(none.metrics.empty());

  EXPECT_THROW(testing::run_node(testing::builtin_node("eval.emitters"), {}, {{"scene", scene}, {"emitters", solved}}), NodeError);
  EXPECT_THROW(testing::run_node(testing::builtin_node("eval.emitters"), {{"reference_file", truth}},
                                 {{"scene", scene}, {"emitters", solved}, {"reference", solved}}),
               NodeError);
}

TEST(EmittersEval, AMissedEmitterIsTheWorstFactor) {
  auto scene = two_object_scene();
  auto run = testing::run_node(testing::builtin_node("eval.emitters"), {},
                               {{"scene", scene}, {"emitters", emitters({2}, {{1, 1, 1}})},
                                {"reference", emitters({0}, {{1, 1, 1}})}});
  EXPECT_EQ(run.metrics.at("emitter_worst_power_factor"), 1e3);
}

}  // namespace
}  // namespace iif
