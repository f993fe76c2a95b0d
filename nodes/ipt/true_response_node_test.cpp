#include <gtest/gtest.h>

#include <cmath>

#include "iif/testing.h"
#include "ipt/values.h"
#include "scene/scene.h"

namespace iif::ipt {
namespace {

const NodeDef& true_response_node() { return testing::builtin_node("ipt.true_response"); }

// A per-channel gamma response like the synthetic generator's, as crf.npy would hold it.
std::shared_ptr<Scene> ldr_scene_with_truth() {
  auto s = std::make_shared<Scene>();
  s->ldr = true;
  const float gammas[3] = {2.0f, 2.2f, 2.4f};
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 1024; ++i) s->truth_crf.curve[c].push_back(std::pow(float(i) / 1023.0f, 1.0f / gammas[c]));
  return s;
}

TEST(TrueResponse, IsTheScenesTrueCurve) {
  auto scene = ldr_scene_with_truth();
  auto run = testing::run_node(true_response_node(), {}, {{"scene", scene}});
  auto r = run.output_as<CameraResponse>("camera_response");
  EXPECT_EQ(r->source, "truth");
  EXPECT_EQ(r->crf.intervals(), 32);
  // Per channel it follows its own gamma (the least-knot fit of the table), not a shared curve.
  for (int c = 0; c < 3; ++c)
    for (float x : {0.05f, 0.2f, 0.5f, 0.8f, 1.0f})
      EXPECT_NEAR(r->crf.apply(c, x), scene->truth_crf.curve[c][size_t(std::lround(x * 1023))], 4e-3f) << c << " " << x;
  EXPECT_GT(std::fabs(r->crf.apply(0, 0.2f) - r->crf.apply(2, 0.2f)), 0.05f);
  ASSERT_TRUE(run.metrics.count("table_l2"));
  EXPECT_LT(run.metrics.at("table_l2"), 1e-5);
  EXPECT_GE(run.metrics.at("table_l2"), 0.0);
}

TEST(TrueResponse, HdrOrMissingTruthIsANodeError) {
  auto hdr = ldr_scene_with_truth();
  hdr->ldr = false;
  EXPECT_THROW(testing::run_node(true_response_node(), {}, {{"scene", hdr}}), NodeError);
  auto none = std::make_shared<Scene>();
  none->ldr = true;
  EXPECT_THROW(testing::run_node(true_response_node(), {}, {{"scene", none}}), NodeError);
}

}  // namespace
}  // namespace iif::ipt
