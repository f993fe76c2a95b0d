// The scene.load_fipt / scene.load_nerfstudio nodes through the registry with a minimal
// NodeContext: outputs, metrics, warnings, errors as NodeError naming the file, the
// fingerprint reacting to file changes, the memory cache policy, and the Scene value's
// serialisation round trip.
#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include "iif/registry.h"
#include "scene/colmap_fixture.h"
#include "scene/fipt_fixture.h"

namespace iif {
namespace {

class FakeContext final : public NodeContext {
 public:
  FakeContext(const NodeSchema& s, nlohmann::json params) : schema_(s), params_(std::move(params)) {
    for (const auto& p : s.params)
      if (!params_.contains(p.name)) params_[p.name] = p.default_value;
  }
  const std::string& node_id() const override { return id_; }
  const NodeSchema& schema() const override { return schema_; }
  const nlohmann::json& params() const override { return params_; }
  ValuePtr input(std::string_view) const override { return nullptr; }
  void output(std::string_view port, ValuePtr value) override { out[std::string(port)] = value; }
  uint64_t seed() const override { return 1; }
  void progress(double f, std::string_view) override { last_progress = f; }
  bool cancelled() const override { return false; }
  void log(LogLevel level, std::string_view m) override {
    if (level == LogLevel::Warning) warnings.emplace_back(m);
  }
  void skip(std::string_view) override {}
  void metric(std::string_view name, double value) override { metrics[std::string(name)] = value; }
  std::map<std::string, ValuePtr> out;
  std::map<std::string, double> metrics;
  std::vector<std::string> warnings;
  double last_progress = 0;

 private:
  std::string id_ = "load";
  const NodeSchema& schema_;
  nlohmann::json params_;
};

using scene::testing::FiptFixture;

TEST(LoadFiptNode, OutputsTheSceneWithMetricsAndMemoryCache) {
  FiptFixture fx("node");
  fx.ldr = true;
  fx.write_all();
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("scene.load_fipt");
  ASSERT_NE(def, nullptr);
  EXPECT_EQ(def->cache, CachePolicy::Memory);
  FakeContext ctx(def->schema, {{"path", fx.root.string()}, {"scale_down", 2}, {"max_views", 2}});
  def->run(ctx);
  auto s = std::dynamic_pointer_cast<const Scene>(ctx.out.at("scene"));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->views.size(), 2u);
  EXPECT_EQ(s->views[0].camera.width, 4);
  EXPECT_TRUE(s->ldr);
  EXPECT_EQ(ctx.metrics.at("views"), 2.0);
  EXPECT_EQ(ctx.metrics.at("objects"), 2.0);
  EXPECT_EQ(ctx.metrics.at("triangles"), 4.0);
  EXPECT_DOUBLE_EQ(ctx.last_progress, 1.0);
  EXPECT_TRUE(ctx.warnings.empty());
}

TEST(LoadFiptNode, BadInputIsANodeErrorNamingTheFile) {
  FiptFixture fx("node_err");
  fx.write_all();
  std::filesystem::remove(fx.train() / "Image" / "001_0001.exr");
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("scene.load_fipt");
  FakeContext ctx(def->schema, {{"path", fx.root.string()}});
  try {
    def->run(ctx);
    FAIL() << "expected a NodeError";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("frame count mismatch"), std::string::npos) << e.what();
  }
}

TEST(LoadFiptNode, FingerprintChangesWhenAnInputFileChanges) {
  FiptFixture fx("node_fp");
  fx.write_all();
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("scene.load_fipt");
  ASSERT_TRUE(def->fingerprint);
  FakeContext ctx(def->schema, {{"path", fx.root.string()}});
  Hash128 a = def->fingerprint(ctx.params());
  EXPECT_EQ(def->fingerprint(ctx.params()), a);
  write_image(fx.train() / "Roughness" / "001_0001.exr", Image(fx.width, fx.height, 1, 0.9f));
  Hash128 b = def->fingerprint(ctx.params());
  EXPECT_NE(a, b);
  std::ofstream(fx.root / "scene.obj", std::ios::app) << "# a comment\n";
  EXPECT_NE(def->fingerprint(ctx.params()), b);
}

TEST(LoadNerfstudioNode, IsRegisteredWithItsParameters) {
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("scene.load_nerfstudio");
  ASSERT_NE(def, nullptr);
  EXPECT_EQ(def->cache, CachePolicy::Memory);
  for (const char* p : {"path", "transforms", "images_dir", "mesh", "face_property", "segmentation", "nan_policy",
                        "max_views", "scale_down", "object_from", "index_offset"})
    EXPECT_NE(def->schema.find_param(p), nullptr) << p;
  ASSERT_NE(def->schema.find_output("scene"), nullptr);
  FakeContext ctx(def->schema, {{"path", "/nonexistent/scannetpp/scene"}});
  EXPECT_THROW(def->run(ctx), NodeError);
  EXPECT_FALSE(def->fingerprint(ctx.params()).is_zero());  // missing files hash, never throw
}

using scene::testing::ColmapFixture;

std::string node_error(const NodeDef* def, FakeContext& ctx) {
  try {
    def->run(ctx);
  } catch (const NodeError& e) {
    return e.what();
  }
  return "";
}

TEST(LoadColmapNode, OutputsTheSceneAndNamesABadCameraModel) {
  ColmapFixture fx("node");
  fx.write_all();
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("scene.load_colmap");
  ASSERT_NE(def, nullptr);
  EXPECT_EQ(def->cache, CachePolicy::Memory);
  FakeContext ctx(def->schema, {{"path", fx.root.string()}});
  def->run(ctx);
  auto s = std::dynamic_pointer_cast<const Scene>(ctx.out.at("scene"));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->views.size(), 3u);
  EXPECT_EQ(ctx.metrics.at("views"), 3.0);
  Hash128 a = def->fingerprint(ctx.params());
  fx.model.cameras[0].model = scene::ColmapModelId::Fov;
  fx.model.cameras[0].params = {20, 22, 7.5, 5, 0.1};
  fx.write_model();
  EXPECT_NE(def->fingerprint(ctx.params()), a);
  FakeContext bad(def->schema, {{"path", fx.root.string()}});
  std::string e = node_error(def, bad);
  EXPECT_NE(e.find("cameras.txt: camera 1: camera model FOV is not supported"), std::string::npos) << e;
}

TEST(LoadSceneNode, RecognisesTheLayoutAndLoadsWhatItsOwnLoaderLoads) {
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("scene.load");
  ASSERT_NE(def, nullptr);
  EXPECT_EQ(def->cache, CachePolicy::Memory);
  ColmapFixture col("scene_node");
  col.write_all();
  FiptFixture fipt("scene_node");
  fipt.write_all();
  for (auto [root, own] : {std::pair{col.root, "scene.load_colmap"}, std::pair{fipt.root, "scene.load_fipt"}}) {
    FakeContext ctx(def->schema, {{"path", root.string()}});
    def->run(ctx);
    FakeContext own_ctx(reg.find_node(own)->schema, {{"path", root.string()}});
    reg.find_node(own)->run(own_ctx);
    auto s = std::dynamic_pointer_cast<const Scene>(ctx.out.at("scene"));
    auto t = std::dynamic_pointer_cast<const Scene>(own_ctx.out.at("scene"));
    ASSERT_TRUE(s && t);
    EXPECT_EQ(s->content_hash(), t->content_hash()) << own;
    EXPECT_EQ(ctx.metrics, own_ctx.metrics) << own;
    EXPECT_EQ(def->fingerprint(ctx.params()), def->fingerprint(ctx.params()));
  }
  // Named: the layout's loader runs and says what is missing.
  FakeContext named(def->schema, {{"path", col.root.string()}, {"layout", "fipt"}});
  EXPECT_NE(node_error(def, named).find("transforms.json"), std::string::npos);
  // A parameter the layout does not read, set: an error naming it.
  FakeContext stray(def->schema, {{"path", fipt.root.string()}, {"sparse", "sparse/1"}});
  std::string e = node_error(def, stray);
  EXPECT_NE(e.find("parameter 'sparse' = \"sparse/1\" applies to the colmap layout only, but the scene is loaded as fipt"),
            std::string::npos) << e;
  FakeContext stray2(def->schema, {{"path", col.root.string()}, {"images", "hdr"}});
  EXPECT_NE(node_error(def, stray2).find("parameter 'images'"), std::string::npos);
  // Nothing recognisable: the run says so, the fingerprint does not throw.
  FakeContext none(def->schema, {{"path", (col.root / "images").string()}});
  EXPECT_NE(node_error(def, none).find("no scene layout recognised"), std::string::npos);
  EXPECT_FALSE(def->fingerprint(none.params()).is_zero());
}

TEST(SceneValue, SerialisationRoundTripsALoadedScene) {
  FiptFixture fx("serial");
  fx.ldr = true;
  fx.write_all();
  scene::LoadReport rep;
  auto s = scene::load_fipt(fx.root, {}, rep);
  Writer w;
  s->serialize(w);
  Reader r(w.buffer());
  auto back = Scene::deserialize(r);
  EXPECT_TRUE(r.at_end());
  EXPECT_EQ(back->content_hash(), s->content_hash());
  EXPECT_EQ(back->views.size(), 3u);
  EXPECT_EQ(back->mesh.object_names, s->mesh.object_names);
  EXPECT_EQ(back->views[2].exposure, s->views[2].exposure);
  EXPECT_EQ(back->views[1].object_index, s->views[1].object_index);
  EXPECT_EQ(back->truth_crf.curve[1], s->truth_crf.curve[1]);
  EXPECT_TRUE(back->ldr);
  // A different scene hashes differently.
  scene::LoadOptions two;
  two.max_views = 2;
  auto s2 = scene::load_fipt(fx.root, two, rep);
  EXPECT_NE(s2->content_hash(), s->content_hash());
  EXPECT_NE(Registry::with_builtins().find_type("Scene"), nullptr);
}

}  // namespace
}  // namespace iif
