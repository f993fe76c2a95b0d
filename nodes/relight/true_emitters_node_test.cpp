#include <gtest/gtest.h>

#include "iif/testing.h"
#include "ipt/values.h"
#include "render/test_meshes.h"
#include "scene/scene.h"
#include "synth/room.h"

namespace iif {
namespace {

const NodeDef& true_emitters_node() { return testing::builtin_node("relight.true_emitters"); }

TEST(TrueEmitters, AreTheGeneratorsEmittersOfTheSeed) {
  const synth::SynthRoom room = synth::make_room(0);
  ASSERT_FALSE(room.emitters.empty());
  auto scene = std::make_shared<Scene>();
  scene->mesh = room.mesh;
  auto run = testing::run_node(true_emitters_node(), {{"seed", 0}}, {{"scene", scene}});
  auto e = run.output_as<ipt::EmitterSet>("emitters");
  EXPECT_EQ(e->emitters.triangles, room.emitters.triangles);
  ASSERT_EQ(e->emitters.radiance.size(), room.emitters.radiance.size());
  for (size_t i = 0; i < e->emitters.radiance.size(); ++i) EXPECT_EQ(length(e->emitters.radiance[i] - room.emitters.radiance[i]), 0.0f);
  EXPECT_EQ(run.metrics.at("emitters"), double(room.emitters.triangles.size()));
  EXPECT_TRUE(e->pruned.empty());
}

TEST(TrueEmitters, AnotherScenesMeshIsANodeError) {
  auto scene = std::make_shared<Scene>();
  scene->mesh = test_meshes::make_room(0);  // not the generator's room
  try {
    testing::run_node(true_emitters_node(), {{"seed", 0}}, {{"scene", scene}});
    FAIL() << "expected a NodeError";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("not the scene this seed makes"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace iif
