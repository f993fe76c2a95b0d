#include <gtest/gtest.h>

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

}  // namespace
}  // namespace iif
