// End to end on the COLMAP layout: the `tiny` synthetic scene (HDR input) is written as the
// folder COLMAP leaves (sparse/0/*.bin with the exact poses, images/, scene.obj,
// ground_truth/), graphs/iif.json runs on it unchanged (scene.load recognises the layout), and
// every metric equals the run on the scene's own FIPT folder. Then the same folder without
// ground_truth/: the evaluation skips and says why. Small budgets, as pipeline_test.
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string_view>

#include "iif/cache.h"
#include "iif/executor.h"
#include "iif/graph.h"
#include "iif/registry.h"
#include "iif/verify.h"
#include "scene/colmap_export.h"
#include "scene/fipt_loader.h"
#include "synth/dataset.h"

namespace fs = std::filesystem;
using namespace iif;

namespace {

fs::path source_dir() {
  const char* s = std::getenv("IIF_SOURCE_DIR");
  return s ? fs::path(s) : fs::current_path();
}

class ColmapPipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("iif_colmap_pipeline_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    synth::DatasetOptions d;
    d.preset = synth::preset_by_name("tiny");
    d.input = "hdr";
    fs::create_directories(fipt());
    synth::FolderSink sink(fipt());
    synth::generate_dataset(d, sink);
    scene::LoadReport rep;
    auto s = scene::load_fipt(fipt(), {}, rep);
    scene::ColmapExportOptions eo;
    eo.binary = true;
    scene::write_colmap_folder(*s, colmap(), eo);
    // The candidates and the emitter truth are the method's inputs beside any layout.
    for (const char* d : {"1_single_view_prediction", "truth"})
      fs::copy(fipt() / d, colmap() / d, fs::copy_options::recursive);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path fipt() { return dir_ / "fipt"; }
  static fs::path colmap() { return dir_ / "colmap"; }

  static RunResult run(const fs::path& scene, const std::vector<std::string>& outputs) {
    std::vector<Override> o;
    for (const char* s : {"fuse.epochs=2", "fuse.levels=8", "fuse.log2_table=14", "fuse.batch=4096", "candidates.K=4",
                          "*lighting.spp=16", "*cache.diffuse_spp=16", "*cache.level_spp=[4,8,8,8,8,8]",
                          "render_eval.spp=4", "render_eval.texel_budget=16384",
                          // The two layouts give the same poses up to float rounding (quaternions),
                          // and the roughness guard's per-object verdict (a loss ratio against a
                          // margin) flipped on one small object between them, which moved the
                          // re-solved lighting's rgb_hdr by 0.3 %. This test is about the layouts;
                          // the guard has its own tests (ipt_fit_guard_test).
                          "*fit.holdout_roughness=false"})
      o.push_back(Override::parse(s));
    o.push_back(Override::parse("scene=" + scene.string()));
    Registry registry = Registry::with_builtins();
    Graph g = load_graph(source_dir() / "graphs/iif.json", registry, o);
    RunOptions opt;
    opt.threads = 2;
    opt.outputs = outputs;
    return run_graph(g, registry, opt);
  }
  static fs::path dir_;
};
fs::path ColmapPipeline::dir_;

TEST_F(ColmapPipeline, TheGraphRunsOnTheColmapFolderAsOnTheFiptFolder) {
  const std::vector<std::string> outputs{"fused_metrics", "metrics", "render_metrics"};
  RunResult a = run(fipt(), outputs);
  ASSERT_TRUE(a.ok()) << a.error;
  RunResult b = run(colmap(), outputs);
  ASSERT_TRUE(b.ok()) << b.error;
  ASSERT_NE(b.find("scene"), nullptr);
  EXPECT_EQ(b.find("scene")->type, "scene.load");
  size_t compared = 0;
  for (const auto& [key, value] : a.metrics) {
    if (key.rfind("eval.", 0) != 0 && key.rfind("fused_eval.", 0) != 0 && key.rfind("render_eval.", 0) != 0) continue;
    // render_eval's seconds_* say where its time went: timings, not results (named as --verify
    // leaves them out, iif/verify.h).
    if (is_timing_name(std::string_view(key).substr(key.find('.') + 1))) continue;
    ASSERT_TRUE(b.metrics.count(key)) << key;
    // The same Scene (colmap_loader_test checks it value for value) through the same seeded
    // stages; the allowance covers float poses through quaternions and the thread schedule. The
    // re-render reads the re-solved emitters, and at this test's 16 lighting samples the float
    // poses already move the lighting solve's per-object residuals by up to 1 % (floor 0.5245 vs
    // 0.5302): measured rgb_hdr 18.918 vs 18.903 dB, SSIM 0.2694 vs 0.2710 (materials agree to
    // 1e-4), so the re-render's allowance is 1 %.
    const double tolerance = key.rfind("render_eval.", 0) == 0 ? 1e-2 : 1e-3;
    EXPECT_NEAR(b.metrics.at(key), value, tolerance * std::max(1.0, std::abs(value))) << key;
    ++compared;
  }
  EXPECT_GT(compared, 10u);
  EXPECT_TRUE(std::isfinite(b.metrics.at("eval.albedo_gt_affine_psnr")));
}

TEST_F(ColmapPipeline, WithoutGroundTruthTheEvaluationSkipsAndSaysWhy) {
  const fs::path bare = dir_ / "colmap_bare";
  fs::copy(colmap(), bare, fs::copy_options::recursive);
  fs::remove_all(bare / "ground_truth");
  RunResult r = run(bare, {"fused_metrics"});
  ASSERT_TRUE(r.ok()) << r.error;
  const NodeRecord* e = r.find("fused_eval");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->status, NodeStatus::Skipped);
  EXPECT_NE(e->reason.find("no ground-truth materials"), std::string::npos) << e->reason;
}

}  // namespace
