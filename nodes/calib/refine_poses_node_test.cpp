// The calib.refine_poses node through the registry, with a minimal NodeContext.
#include <gtest/gtest.h>

#include <map>

#include "calib/pose_refine.h"
#include "calib/textured_room_testing.h"
#include "iif/registry.h"

namespace iif {
namespace {

class FakeContext final : public NodeContext {
 public:
  FakeContext(const NodeSchema& s, nlohmann::json params, std::map<std::string, ValuePtr> in, uint64_t seed)
      : schema_(s), params_(std::move(params)), in_(std::move(in)), seed_(seed) {
    for (const auto& p : s.params)
      if (!params_.contains(p.name)) params_[p.name] = p.default_value;
  }
  const std::string& node_id() const override { return id_; }
  const NodeSchema& schema() const override { return schema_; }
  const nlohmann::json& params() const override { return params_; }
  ValuePtr input(std::string_view port) const override {
    auto it = in_.find(std::string(port));
    return it == in_.end() ? nullptr : it->second;
  }
  void output(std::string_view port, ValuePtr value) override { out[std::string(port)] = value; }
  uint64_t seed() const override { return seed_; }
  void progress(double, std::string_view) override {}
  bool cancelled() const override { return false; }
  void log(LogLevel, std::string_view) override {}
  void skip(std::string_view) override {}
  void metric(std::string_view name, double value) override { metrics[std::string(name)] = value; }
  std::map<std::string, ValuePtr> out;
  std::map<std::string, double> metrics;

 private:
  std::string id_ = "refine";
  const NodeSchema& schema_;
  nlohmann::json params_;
  std::map<std::string, ValuePtr> in_;
  uint64_t seed_;
};

TEST(RefinePosesNode, MovesPerturbedPosesTowardsTheTruth) {
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("calib.refine_poses");
  ASSERT_NE(def, nullptr);
  auto truth = calib::testing::textured_room(8, 96, 72, 2);
  Pcg32 rng(11, 3);
  std::vector<Camera> cams;
  for (const View& v : truth->views) {
    cams.push_back(v.camera);
    cams.back().c2w = calib::testing::perturb(v.camera.c2w, 0.5f, 0.01f, rng);
  }
  auto start = calib::scene_with_cameras(*truth, cams);
  FakeContext ctx(def->schema, nlohmann::json{{"points", 10000}, {"levels", 3}, {"coarsest_blur", 2.0}}, {{"scene", start}}, 7);
  def->run(ctx);
  auto out = std::dynamic_pointer_cast<const Scene>(ctx.out.at("scene"));
  ASSERT_TRUE(out);
  ASSERT_EQ(out->views.size(), start->views.size());
  double before = 0, after = 0;
  for (size_t v = 0; v < out->views.size(); ++v) {
    EXPECT_EQ(out->views[v].image.data, start->views[v].image.data);
    EXPECT_EQ(out->views[v].camera.fx, start->views[v].camera.fx);
    before += calib::rotation_difference_deg(start->views[v].camera.c2w, truth->views[v].camera.c2w);
    after += calib::rotation_difference_deg(out->views[v].camera.c2w, truth->views[v].camera.c2w);
  }
  EXPECT_LT(after, 0.5 * before);
  EXPECT_GT(ctx.metrics.at("mean_rotation_deg"), 0.1);
  EXPECT_LT(ctx.metrics.at("residual_after"), ctx.metrics.at("residual_before"));
  EXPECT_EQ(ctx.metrics.at("kept_views"), 0);
}

TEST(RefinePosesNode, LevelsZeroPassesTheSceneThrough) {
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("calib.refine_poses");
  ASSERT_NE(def, nullptr);
  auto scene = calib::testing::textured_room(2, 32, 24, 1);
  FakeContext ctx(def->schema, nlohmann::json{{"levels", 0}}, {{"scene", scene}}, 7);
  def->run(ctx);
  EXPECT_EQ(ctx.out.at("scene"), scene);
}

}  // namespace
}  // namespace iif
