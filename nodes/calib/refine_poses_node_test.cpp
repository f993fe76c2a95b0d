// The calib.refine_poses node through the registry (iif::testing::run_node).
#include <gtest/gtest.h>

#include <map>

#include "calib/pose_refine.h"
#include "calib/textured_room_testing.h"
#include "iif/testing.h"

namespace iif {
namespace {

const NodeDef& node() { return testing::builtin_node("calib.refine_poses"); }

TEST(RefinePosesNode, MovesPerturbedPosesTowardsTheTruth) {
  auto truth = calib::testing::textured_room(8, 96, 72, 2);
  Pcg32 rng(11, 3);
  std::vector<Camera> cams;
  for (const View& v : truth->views) {
    cams.push_back(v.camera);
    cams.back().c2w = calib::testing::perturb(v.camera.c2w, 0.5f, 0.01f, rng);
  }
  auto start = calib::scene_with_cameras(*truth, cams);
  auto run = testing::run_node(node(), {{"points", 10000}, {"levels", 3}, {"coarsest_blur", 2.0}}, {{"scene", start}}, 7);
  auto out = run.output_as<Scene>("scene");
  ASSERT_EQ(out->views.size(), start->views.size());
  double before = 0, after = 0;
  for (size_t v = 0; v < out->views.size(); ++v) {
    EXPECT_EQ(out->views[v].image.data, start->views[v].image.data);
    EXPECT_EQ(out->views[v].camera.fx, start->views[v].camera.fx);
    before += calib::rotation_difference_deg(start->views[v].camera.c2w, truth->views[v].camera.c2w);
    after += calib::rotation_difference_deg(out->views[v].camera.c2w, truth->views[v].camera.c2w);
  }
  EXPECT_LT(after, 0.5 * before);
  EXPECT_GT(run.metrics.at("mean_rotation_deg"), 0.1);
  EXPECT_LT(run.metrics.at("residual_after"), run.metrics.at("residual_before"));
  EXPECT_EQ(run.metrics.at("kept_views"), 0);
}

TEST(RefinePosesNode, LevelsZeroPassesTheSceneThrough) {
  auto scene = calib::testing::textured_room(2, 32, 24, 1);
  auto run = testing::run_node(node(), {{"levels", 0}}, {{"scene", scene}}, 7);
  EXPECT_EQ(run.outputs.at("scene"), scene);
}

}  // namespace
}  // namespace iif
