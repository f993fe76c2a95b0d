// End to end: make the `tiny` synthetic scene, run graphs/iif.json through the engine with small
// budgets (every stage, a few seconds), and check what comes out: every named output, finite
// metrics in range, a reconstruction.json that passes its schema, a glTF that tinygltf reads
// back, relit frames, and a warm re-run that executes no node.
#include <unistd.h>

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <filesystem>

#include "export/export_json.h"
#include "iif/cache.h"
#include "iif/executor.h"
#include "iif/graph.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "synth/dataset.h"

namespace fs = std::filesystem;
using namespace iif;

namespace {

fs::path source_dir() {
  const char* s = std::getenv("IIF_SOURCE_DIR");
  return s ? fs::path(s) : fs::current_path();
}

class Pipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("iif_pipeline_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    synth::make_scene("tiny", dir_ / "scene", 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::vector<Override> overrides() {
    std::vector<Override> o;
    for (const char* s : {"fuse.epochs=2", "fuse.levels=8", "fuse.log2_table=14", "fuse.batch=4096",
                          "candidates.K=4", "*lighting.spp=16", "*cache.diffuse_spp=16",  // both passes
                          "*cache.level_spp=[4,8,8,8,8,8]", "render_eval.spp=4", "render_eval.texel_budget=16384",
                          "relight.spp=4", "relight.texel_budget=16384", "export_gltf.texel_budget=16384",
                          "export_json.samples=4096"})
      o.push_back(Override::parse(s));
    o.push_back(Override::parse("scene=" + (dir_ / "scene").string()));
    return o;
  }
  static fs::path dir_;
};
fs::path Pipeline::dir_;

TEST_F(Pipeline, WholeMethodRunsAndItsOutputsAreSound) {
  Registry registry = Registry::with_builtins();
  Graph g = load_graph(source_dir() / "graphs/iif.json", registry, overrides());
  Cache cache(dir_ / "cache");
  RunOptions opt;
  opt.cache = &cache;
  opt.threads = 2;
  RunResult r = run_graph(g, registry, opt);
  ASSERT_TRUE(r.ok()) << r.error;
  for (const char* name : {"metrics", "render_metrics", "reconstruction", "gltf", "relit", "exr_maps"})
    EXPECT_TRUE(r.outputs.count(name)) << name;

  auto metric = [&](const std::string& key) {
    auto it = r.metrics.find(key);
    EXPECT_NE(it, r.metrics.end()) << key;
    return it == r.metrics.end() ? NAN : it->second;
  };
  double iou = metric("render_eval.emission_iou");
  EXPECT_GE(iou, 0.0);
  EXPECT_LE(iou, 1.0);
  EXPECT_TRUE(std::isfinite(metric("render_eval.emission_log_l2")));
  double ldr = metric("render_eval.rgb_ldr_psnr");
  EXPECT_GT(ldr, 10.0);  // a re-render that is garbage would sit near 5-8 dB
  EXPECT_TRUE(std::isfinite(metric("render_eval.rgb_hdr_psnr")));
  EXPECT_GE(metric("render_eval.crf_l2"), 0.0);

  auto files = std::dynamic_pointer_cast<const FileSet>(r.outputs.at("reconstruction"));
  ASSERT_TRUE(files);
  ASSERT_EQ(files->files.size(), 1u);
  auto json = nlohmann::json::parse(files->files[0].bytes.begin(), files->files[0].bytes.end());
  EXPECT_NO_THROW(validate_export_json(json));
  EXPECT_FALSE(json["emitters"].empty());
  EXPECT_TRUE(json["metrics"].contains("emission_iou"));

  auto glb = std::dynamic_pointer_cast<const FileSet>(r.outputs.at("gltf"));
  ASSERT_TRUE(glb);
  tinygltf::Model model;
  std::string err, warn;
  tinygltf::TinyGLTF loader;
  const auto& bytes = glb->files[0].bytes;
  ASSERT_TRUE(loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(bytes.size()))) << err;
  EXPECT_EQ(model.materials.size(), json["objects"].size());

  // LDR input: the first (camera-response) pass runs.
  for (const char* id : {"crf_slf", "crf_lighting", "crf_cache", "crf_fit"}) {
    const NodeRecord* n = r.find(id);
    ASSERT_NE(n, nullptr) << id;
    EXPECT_EQ(n->status, NodeStatus::Ran) << id;
  }

  // The lighting is solved once more with the fitted materials, and the outputs use that solve.
  for (const char* id : {"resolve_slf", "resolve_lighting"}) {
    const NodeRecord* n = r.find(id);
    ASSERT_NE(n, nullptr) << id;
    EXPECT_EQ(n->status, NodeStatus::Ran) << id;
  }
  EXPECT_EQ(g.find("export_json")->inputs.at("emitters").node, "resolve_lighting");

  // Warm re-run: nothing executes.
  RunResult again = run_graph(g, registry, opt);
  ASSERT_TRUE(again.ok()) << again.error;
  EXPECT_EQ(again.count(NodeStatus::Ran), 0u);
}

// HDR input: the first pass exists only to fit the camera response, so it skips and says why;
// the final pass and the evaluation run as usual.
TEST_F(Pipeline, HdrInputSkipsTheCameraResponsePass) {
  synth::DatasetOptions d;
  d.preset = synth::preset_by_name("tiny");
  d.input = "hdr";
  fs::create_directories(dir_ / "hdr_scene");
  synth::FolderSink sink(dir_ / "hdr_scene");
  synth::generate_dataset(d, sink);
  Registry registry = Registry::with_builtins();
  auto o = overrides();
  o.push_back(Override::parse("scene=" + (dir_ / "hdr_scene").string()));
  Graph g = load_graph(source_dir() / "graphs/iif.json", registry, o);
  Cache cache(dir_ / "cache");
  RunOptions opt;
  opt.cache = &cache;
  opt.threads = 2;
  opt.outputs = {"fit_report", "render_metrics"};
  RunResult r = run_graph(g, registry, opt);
  ASSERT_TRUE(r.ok()) << r.error;
  for (const char* id : {"crf_slf", "crf_lighting", "crf_cache", "crf_fit"}) {
    const NodeRecord* n = r.find(id);
    ASSERT_NE(n, nullptr) << id;
    EXPECT_EQ(n->status, NodeStatus::Skipped) << id;
    EXPECT_NE(n->reason.find("HDR input"), std::string::npos) << id << ": " << n->reason;
  }
  for (const char* id : {"slf", "lighting", "cache", "fit", "resolve_slf", "resolve_lighting", "render_eval"}) {
    const NodeRecord* n = r.find(id);
    ASSERT_NE(n, nullptr) << id;
    EXPECT_EQ(n->status, NodeStatus::Ran) << id;
  }
  EXPECT_TRUE(std::isfinite(r.metrics.at("render_eval.rgb_hdr_psnr")));
}

}  // namespace
