// The render.gbuffer node through the registry, with a minimal NodeContext.
#include <gtest/gtest.h>

#include <map>

#include "core/rng.h"
#include "iif/registry.h"
#include "render/gbuffer.h"
#include "render/test_meshes.h"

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
  std::string id_ = "gb";
  const NodeSchema& schema_;
  nlohmann::json params_;
  std::map<std::string, ValuePtr> in_;
  uint64_t seed_;
};

std::shared_ptr<Scene> small_scene() {
  auto s = std::make_shared<Scene>();
  s->mesh = test_meshes::make_room(3);
  for (int v = 0; v < 2; ++v) {
    View view;
    view.name = "00" + std::to_string(v) + "_0001";
    view.camera = test_meshes::look_at({0.5f * v, 0, -3}, {0, 0.3f, 0}, {0, -1, 0}, 24, 16, 1.2f);
    s->views.push_back(view);
  }
  return s;
}

TEST(GBufferNode, RendersEveryViewAndMatchesTheLibrary) {
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("render.gbuffer");
  ASSERT_NE(def, nullptr);
  auto scene = small_scene();
  FakeContext ctx(def->schema, nlohmann::json{{"spp", 2}}, {{"scene", scene}}, 1234);
  def->run(ctx);
  auto g = std::dynamic_pointer_cast<const GBuffers>(ctx.out.at("gbuffers"));
  ASSERT_TRUE(g);
  ASSERT_EQ(g->views.size(), 2u);
  EXPECT_EQ(g->views[1].spp, 2);
  EXPECT_DOUBLE_EQ(ctx.metrics.at("hit_fraction"), 1.0);  // inside a closed room
  RayScene rs(scene->mesh);
  GBuffer ref = render_gbuffer(rs, scene->views[1].camera, 2, true, mix_seed(1234, 1));
  ASSERT_EQ(ref.samples.size(), g->views[1].samples.size());
  for (size_t i = 0; i < ref.samples.size(); ++i) ASSERT_EQ(ref.samples[i].position, g->views[1].samples[i].position);
  EXPECT_NE(reg.find_type("GBuffers"), nullptr);
}

TEST(GBufferNode, EmptyMeshIsANodeError) {
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("render.gbuffer");
  ASSERT_NE(def, nullptr);
  auto scene = small_scene();
  scene->mesh = Mesh{};
  FakeContext ctx(def->schema, nlohmann::json::object(), {{"scene", scene}}, 0);
  EXPECT_THROW(def->run(ctx), NodeError);
}

}  // namespace
}  // namespace iif
