#include <gtest/gtest.h>

#include "iif/testing.h"
#include "ipt/slf_completion_testing.h"
#include "scene/scene.h"

namespace iif::ipt {
namespace {

using test_support::Plates;

struct NodeInputs {
  Plates plates;
  std::map<std::string, ValuePtr> inputs() const {
    auto scene = std::make_shared<Scene>();
    scene->mesh = plates.mesh;
    scene->ldr = false;
    auto emitters = std::make_shared<EmitterSet>();
    emitters->emitters = plates.emitters.emitters;
    return {{"scene", scene},
            {"slf", plates.slf},
            {"emitters", emitters},
            {"materials", std::make_shared<test_support::ConstantField>(plates.material)}};
  }
};

const NodeDef& node() { return testing::builtin_node("ipt.complete_slf"); }

TEST(CompleteSlfNode, CompletesTheUnseenFloorAndReportsIt) {
  NodeInputs in;
  auto run = testing::run_node(node(), {{"samples", 8}}, in.inputs());
  auto slf = run.output_as<SurfaceLightField>("slf");
  EXPECT_GT(slf->completed_voxels(), 100u);
  EXPECT_EQ(run.metrics.at("completed_voxels"), double(slf->completed_voxels()));
  EXPECT_GT(run.metrics.at("completed_fraction"), 0.9);  // one reading against a whole floor
  EXPECT_EQ(run.metrics.at("outside_cube_fraction"), 0.0);
  EXPECT_GT(run.metrics.at("mean_completed_radiance"), 0.0);
  EXPECT_GT(slf->lookup(Vec3f(0, 0.001f, 0)).y, 0.0f);
}

TEST(CompleteSlfNode, ZeroSamplesPassesTheFieldThroughUnchanged) {
  NodeInputs in;
  auto run = testing::run_node(node(), {{"samples", 0}}, in.inputs());
  auto slf = run.output_as<SurfaceLightField>("slf");
  EXPECT_EQ(slf.get(), in.plates.slf.get());
  EXPECT_EQ(slf->completed_voxels(), 0u);
}

}  // namespace
}  // namespace iif::ipt
