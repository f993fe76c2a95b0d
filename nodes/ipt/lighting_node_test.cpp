// ipt.lighting as a node on the `tiny` synthetic scene: the stress case of issue 13 (every LDR
// pixel saturated, which kept the per-triangle solve in nnls_normal_equations for more than
// 10 min) must end, group its unknowns by object and say that the input is saturated; the
// per-object residual report is published on the clean scene.
#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "fusion/material_field.h"
#include "iif/testing.h"
#include "ipt/lighting_pipeline.h"
#include "ipt/node_common.h"
#include "ipt/surface_light_field.h"
#include "ipt/values.h"
#include "render/gbuffer.h"
#include "ipt/constant_field_testing.h"
#include "scene/fipt_loader.h"
#include "synth/dataset.h"

namespace fs = std::filesystem;

namespace iif::ipt {
namespace {

class TinyScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("iif_lighting_node_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    synth::make_scene("tiny", dir_, 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::map<std::string, ValuePtr> inputs(bool white) {
    scene::LoadReport report;
    std::shared_ptr<Scene> scene = scene::load_fipt(dir_, scene::LoadOptions{}, report);
    if (white)
      for (auto& v : scene->views) std::fill(v.image.data.begin(), v.image.data.end(), 1.0f);
    auto g = testing::run_node(testing::builtin_node("render.gbuffer"), {}, {{"scene", scene}});
    auto gb = g.output_as<GBuffers>("gbuffers");
    auto slf = testing::run_node(testing::builtin_node("ipt.surface_light_field"), {},
                                 {{"scene", scene}, {"gbuffers", gb}});
    return {{"scene", scene}, {"gbuffers", gb}, {"slf", slf.outputs.at("slf")}, {"materials", std::make_shared<test_support::ConstantField>(test_support::constant_sample(Vec3f(0.5f), 0.8f, 0.0f))}};
  }
  static bool logged(const testing::NodeRun& r, const std::string& text) {
    for (const auto& l : r.log)
      if (l.find(text) != std::string::npos) return true;
    return false;
  }
  static fs::path dir_;
};
fs::path TinyScene::dir_;

const nlohmann::json kSmall = {{"spp", 8}, {"reflection_samples", 8}};

TEST_F(TinyScene, SaturatedInputEndsGroupedAndSaysSo) {
  auto run = testing::run_node(testing::builtin_node("ipt.lighting"), kSmall, inputs(true));
  EXPECT_GT(run.metrics.at("saturated_fraction"), 0.99);
  EXPECT_TRUE(logged(run, "input saturated")) << "no saturation warning";
  EXPECT_EQ(run.metrics.at("emitters_grouped_by_object"), 1.0);
  EXPECT_TRUE(logged(run, "one emission unknown per object"));
  EXPECT_EQ(run.metrics.at("solve_converged"), 1.0);
  auto em = run.output_as<EmitterSet>("emitters");
  EXPECT_FALSE(em->emitters.triangles.empty());
}

// The time cap: with a solve budget of zero seconds left after the first sweep the solve still
// ends (one sweep per NNLS) and the node warns.
TEST_F(TinyScene, SolveTimeCapEndsWithAWarning) {
  nlohmann::json p = kSmall;
  p["solve_seconds"] = 1e-9;
  p["max_emitter_unknowns"] = 1 << 24;  // per-triangle unknowns: what stalled before
  p["max_emitter_pixel_fraction"] = 1.0;
  auto in = inputs(true);
  auto run = testing::run_node(testing::builtin_node("ipt.lighting"), p, in);
  EXPECT_TRUE(logged(run, "time cap")) << "no time-cap warning";
  EXPECT_EQ(run.metrics.at("emitters_grouped_by_object"), 0.0);
  EXPECT_EQ(run.metrics.at("solve_converged"), 0.0);
}

TEST_F(TinyScene, CleanInputReportsResidualsPerObject) {
  auto run = testing::run_node(testing::builtin_node("ipt.lighting"), kSmall, inputs(false));
  EXPECT_LT(run.metrics.at("saturated_fraction"), 0.5);
  EXPECT_FALSE(logged(run, "input saturated"));
  EXPECT_EQ(run.metrics.at("emitters_grouped_by_object"), 0.0);
  ASSERT_TRUE(run.metrics.count("residual"));
  size_t objects = 0;
  for (const auto& [name, v] : run.metrics)
    if (name.rfind("residual.", 0) == 0) {
      ++objects;
      EXPECT_GE(v, 0.0) << name;
    }
  EXPECT_GT(objects, 2u);
  EXPECT_GE(run.metrics.at("residual_worst"), run.metrics.at("residual"));
  EXPECT_TRUE(run.metrics.count("unobserved_candidates"));
}

// The node is an adapter of solve_lighting (ipt/lighting_pipeline.h): with the same inputs,
// options and seed it publishes the result's metrics (the wall-clock times aside), its log in
// order, and its emitters.
TEST_F(TinyScene, NodePublishesWhatTheLightingPipelineReturns) {
  auto in = inputs(false);
  const uint64_t seed = 5;
  auto run = testing::run_node(testing::builtin_node("ipt.lighting"), kSmall, in, seed);
  auto scene = std::dynamic_pointer_cast<const Scene>(in.at("scene"));
  LightingPipelineOptions o;
  o.spp = kSmall.at("spp").get<int>();
  o.reflection_samples = kSmall.at("reflection_samples").get<int>();
  o.seed = seed;
  LightingResult r = solve_lighting(*scene, *std::dynamic_pointer_cast<const GBuffers>(in.at("gbuffers")),
                                    *std::dynamic_pointer_cast<const SurfaceLightField>(in.at("slf")),
                                    *std::dynamic_pointer_cast<const MaterialField>(in.at("materials")),
                                    response_for(*scene, nullptr, 2.2), o);
  ASSERT_EQ(run.metrics.size(), r.metrics.size());
  for (const auto& [name, v] : r.metrics) {
    ASSERT_TRUE(run.metrics.count(name)) << name;
    if (name.find("seconds") == std::string::npos) {
      EXPECT_EQ(run.metrics.at(name), v) << name;
    }
  }
  size_t next = 0;  // the node may log more (its input checks) before
  for (const auto& m : r.log) {
    const std::string line = (m.level == LightingMessage::Level::Warning ? "warning: " : "info: ") + m.text;
    while (next < run.log.size() && run.log[next] != line) ++next;
    ASSERT_LT(next, run.log.size()) << "not published in order: " << line;
  }
  auto em = run.output_as<EmitterSet>("emitters");
  EXPECT_EQ(em->emitters.triangles, r.emitters->emitters.triangles);
  ASSERT_EQ(em->emitters.radiance.size(), r.emitters->emitters.radiance.size());
  for (size_t i = 0; i < em->emitters.radiance.size(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(em->emitters.radiance[i][c], r.emitters->emitters.radiance[i][c]);
  EXPECT_EQ(em->pruned, r.emitters->pruned);
  EXPECT_EQ(em->unobserved.size(), r.emitters->unobserved.size());
  EXPECT_EQ(run.skipped, !r.skipped.empty());
}

}  // namespace
}  // namespace iif::ipt
