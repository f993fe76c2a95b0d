// Node-level tests: every node of the fusion slot can stand in for fusion.ngp_match (same port
// names and types), the baselines run through the node contract on a small synthetic input,
// eval.materials skips a scene without ground truth, and import errors name the folder.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include <unistd.h>

#include "core/image_io.h"
#include "fusion/alignment.h"
#include "fusion/candidates.h"
#include "fusion/material_field.h"
#include "fusion/material_maps.h"
#include "fusion/segments.h"
#include "iif/testing.h"
#include "iif/values.h"
#include "render/gbuffer.h"
#include "render/test_meshes.h"
#include "scene/scene.h"

namespace iif {
namespace {

const NodeDef& node(const char* id) { return testing::builtin_node(id); }

TEST(FusionNodes, SlotNodesShareThePortsOfNgpMatch) {
  const NodeDef& ngp = node("fusion.ngp_match");
  for (const char* id : {"fusion.raw_candidate", "fusion.per_object_mean", "fusion.per_texel_mean",
                         "fusion.parametric_only"}) {
    const NodeDef& d = node(id);
    for (const auto& in : ngp.schema.inputs) {
      const PortSpec* p = d.schema.find_input(in.name);
      ASSERT_NE(p, nullptr) << id << " lacks input " << in.name;
      EXPECT_EQ(p->type, in.type) << id << "." << in.name;
    }
    for (const auto& in : d.schema.inputs) EXPECT_NE(ngp.schema.find_input(in.name), nullptr) << id << "." << in.name;
    for (const auto& out : ngp.schema.outputs) {
      const PortSpec* p = d.schema.find_output(out.name);
      ASSERT_NE(p, nullptr) << id << " lacks output " << out.name;
      EXPECT_EQ(p->type, out.type);
    }
  }
}

// A 4x2 view looking down +z at a plane z = 3, two objects (left / right half), K = 3.
struct Fixture {
  std::shared_ptr<Scene> scene = std::make_shared<Scene>();
  std::shared_ptr<GBuffers> g = std::make_shared<GBuffers>();
  std::shared_ptr<Candidates> c = std::make_shared<Candidates>();
  Fixture() {
    View v;
    v.name = "000_0001";
    v.camera.width = 4, v.camera.height = 2, v.camera.fx = v.camera.fy = 2, v.camera.cx = 2, v.camera.cy = 1;
    v.object_index = {0, 0, 1, 1, 0, 0, 1, 1};
    scene->views.push_back(v);
    scene->mesh.object_names = {"a", "b"};
    // The plane z = 3 as two quads, left half object 0, right half object 1 (render_maps casts rays).
    test_meshes::add_quad(scene->mesh, {-4, -2, 3}, {4, 0, 0}, {0, 4, 0}, 0);
    test_meshes::add_quad(scene->mesh, {0, -2, 3}, {4, 0, 0}, {0, 4, 0}, 1);
    GBuffer b;
    b.width = 4, b.height = 2, b.spp = 1;
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 4; ++x)
        b.samples.push_back({Vec3f((x + 0.5f - 2) * 1.5f, (y + 0.5f - 1) * 1.5f, 3.0f), Vec3f(0, 0, -1), 0, x < 2 ? 0 : 1});
    g->views.push_back(b);
    c->K = 3;
    c->views.push_back({4, 2, std::vector<uint8_t>(3 * 8 * 5)});
    for (int k = 0; k < 3; ++k)
      for (int p = 0; p < 8; ++p)
        for (int ch = 0; ch < 5; ++ch) c->views[0].data[(size_t(k) * 8 + p) * 5 + ch] = uint8_t(40 * (k + 1) + p);
  }
};

TEST(FusionNodes, BaselinesRunInTheSlot) {
  Fixture f;
  auto seg = testing::run_node(node("fusion.segments"), {}, {{"scene", f.scene}, {"gbuffers", f.g}})
                 .output_as<Segments>("segments");
  EXPECT_EQ(seg->size(), 2u);
  auto align = testing::run_node(node("fusion.affine_align"), {}, {{"candidates", f.c}, {"segments", seg}})
                   .output_as<Alignment>("alignment");
  EXPECT_EQ(align->S, 2);
  std::map<std::string, ValuePtr> in = {
      {"scene", f.scene}, {"gbuffers", f.g}, {"candidates", f.c}, {"segments", seg}, {"alignment", align}};
  for (const char* id : {"fusion.raw_candidate", "fusion.per_object_mean", "fusion.per_texel_mean",
                         "fusion.parametric_only"}) {
    auto run = testing::run_node(node(id), {}, in);
    auto field = run.output_as<MaterialField>("field");
    EXPECT_EQ(run.output_as<Alignment>("alignment").get(), align.get()) << id << " passes the alignment through";
    auto maps = testing::run_node(node("fusion.render_maps"), {}, {{"field", field}, {"scene", f.scene}});
    auto m = maps.output_as<MaterialMaps>("maps");
    ASSERT_EQ(m->views.size(), 1u);
    for (float v : m->views[0].albedo.data) {
      EXPECT_GT(v, 0.1f) << id;
      EXPECT_LT(v, 0.6f) << id;
    }
    EXPECT_EQ(maps.output_as<FileSet>("files")->files.size(), 6u);
  }
  // raw candidate 1 at pixel (1, 0): byte 80 + 1
  auto raw = testing::run_node(node("fusion.raw_candidate"), {{"index", 1}}, in).output_as<MaterialField>("field");
  auto m = testing::run_node(node("fusion.render_maps"), {}, {{"field", raw}, {"scene", f.scene}})
               .output_as<MaterialMaps>("maps");
  EXPECT_FLOAT_EQ(m->views[0].albedo.at(1, 0, 0), 81 / 255.0f);
  // A stratified render needs a square number of sub-pixel samples: the error names the param.
  try {
    testing::run_node(node("fusion.render_maps"), {{"spp", 8}}, {{"field", raw}, {"scene", f.scene}});
    ADD_FAILURE() << "spp 8 with the stratified pattern was accepted";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("'spp' = 8"), std::string::npos) << e.what();
  }
  try {  // and so do its probes
    testing::run_node(node("fusion.render_maps"), {{"probe_spp", 3}}, {{"field", raw}, {"scene", f.scene}});
    ADD_FAILURE() << "probe_spp 3 with the stratified pattern was accepted";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("'probe_spp' = 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(testing::run_node(node("fusion.raw_candidate"), {{"index", 3}}, in), NodeError);
}

TEST(FusionNodes, EvalSkipsWithoutTruthAndScoresWithIt) {
  Fixture f;
  auto maps = std::make_shared<MaterialMaps>();
  maps->views.push_back(ViewMaps::zeros(4, 2));
  auto run = testing::run_node(node("eval.materials"), {}, {{"scene", f.scene}, {"maps", maps}});
  EXPECT_TRUE(run.skipped);
  EXPECT_TRUE(run.metrics.empty());
  // With truth equal to the prediction (and 11x11-capable size): PSNR at the cap.
  auto scene = std::make_shared<Scene>();
  scene->views = f.scene->views;
  scene->mesh = f.scene->mesh;
  const int W = 16, H = 12;
  scene->views[0].camera.width = W, scene->views[0].camera.height = H;
  scene->views[0].object_index.assign(size_t(W) * H, 0);
  scene->views[0].truth.albedo = Image(W, H, 3, 0.25f);
  scene->views[0].truth.roughness = Image(W, H, 1, 0.5f);
  scene->views[0].truth.metallic = Image(W, H, 1, 0.0f);
  scene->views[0].image = Image(W, H, 3, 0.5f);
  auto m2 = std::make_shared<MaterialMaps>();
  m2->views.push_back(ViewMaps::zeros(W, H));
  m2->views[0].albedo = scene->views[0].truth.albedo;
  m2->views[0].roughness = scene->views[0].truth.roughness;
  auto scored = testing::run_node(node("eval.materials"), {}, {{"scene", scene}, {"maps", m2}});
  EXPECT_FALSE(scored.skipped);
  for (const char* name : {"albedo_psnr", "albedo_ssim", "albedo_l2", "albedo_scaled_psnr", "albedo_gt_affine_psnr",
                           "albedo_gt_affine_ssim", "roughness_l2", "metallic_l2"})
    ASSERT_TRUE(scored.metrics.count(name)) << name;
  EXPECT_EQ(scored.metrics["albedo_psnr"], 100.0);
  EXPECT_EQ(scored.metrics["metallic_l2"], 0.0);
  EXPECT_EQ(scored.output_as<FileSet>("files")->files.size(), 1u);
}

// An LDR capture with an exposure bracket (view 1, 4 stops under view 0) whose single-view
// predictions exist for view 0 only: by default the import skips the bracket, the segments give
// it no pixels, and the fusion nodes run on view 0 alone; read like any view, its missing files
// are an error naming it; segments built without the candidates make the alignment say what to
// connect.
TEST(FusionNodes, ABracketWithoutCandidatesIsLeftOutOfTheFusion) {
  Fixture f;
  f.scene->ldr = true;
  View bracket = f.scene->views[0];
  bracket.name = "001_0001";
  bracket.exposure = 1.0f / 16;
  f.scene->views.push_back(bracket);
  f.g->views.push_back(f.g->views[0]);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("iif_fusion_bracket_" + std::to_string(::getpid()));
  for (int k = 0; k < 3; ++k) {
    char suffix[16];
    std::snprintf(suffix, sizeof suffix, "_%03d.png", k);
    const std::filesystem::path base = dir / "1_single_view_prediction" / "v";
    ImageU8 al(4, 2, 3, uint8_t(60 + 20 * k)), one(4, 2, 1, uint8_t(100));
    write_image_u8(base / "albedo" / (std::string("000_0001") + suffix), al);
    write_image_u8(base / "roughness" / (std::string("000_0001") + suffix), one);
    write_image_u8(base / "metallic" / (std::string("000_0001") + suffix), one);
  }
  auto imported = testing::run_node(node("fusion.import_candidates"), {{"path", dir.string()}, {"K", 3}},
                                    {{"scene", f.scene}});
  auto c = imported.output_as<Candidates>("candidates");
  EXPECT_EQ(imported.metrics["bracket_views_skipped"], 1.0);
  ASSERT_EQ(c->views.size(), 2u);
  EXPECT_TRUE(c->has_view(0));
  EXPECT_FALSE(c->has_view(1));
  try {
    testing::run_node(node("fusion.import_candidates"), {{"path", dir.string()}, {"K", 3}, {"brackets", "read"}},
                      {{"scene", f.scene}});
    ADD_FAILURE() << "brackets read without their files was accepted";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("001_0001"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);

  auto seg_run = testing::run_node(node("fusion.segments"), {}, {{"scene", f.scene}, {"gbuffers", f.g}, {"candidates", c}});
  auto seg = seg_run.output_as<Segments>("segments");
  EXPECT_EQ(seg_run.metrics["views_without_candidates"], 1.0);
  EXPECT_EQ(seg->size(), 2u) << "view 0's two objects only";
  ASSERT_EQ(seg->pixel_segment.size(), 2u);
  EXPECT_TRUE(seg->pixel_segment[1].empty());
  for (const auto& s : seg->segments) EXPECT_EQ(s.view, 0);
  auto align = testing::run_node(node("fusion.affine_align"), {}, {{"candidates", c}, {"segments", seg}})
                   .output_as<Alignment>("alignment");
  std::map<std::string, ValuePtr> in = {
      {"scene", f.scene}, {"gbuffers", f.g}, {"candidates", c}, {"segments", seg}, {"alignment", align}};
  for (const char* id : {"fusion.raw_candidate", "fusion.per_object_mean", "fusion.per_texel_mean",
                         "fusion.parametric_only"}) {
    auto field = testing::run_node(node(id), {}, in).output_as<MaterialField>("field");
    auto m = testing::run_node(node("fusion.render_maps"), {}, {{"field", field}, {"scene", f.scene}})
                 .output_as<MaterialMaps>("maps");
    ASSERT_EQ(m->views.size(), 2u) << id << ": the bracket's view is still rendered";
    // Every candidate of view 0 has albedo 60, 80 or 100 / 255: the fused value lies among them.
    for (float v : m->views[0].albedo.data) {
      EXPECT_GT(v, 0.2f) << id;
      EXPECT_LT(v, 0.42f) << id;
    }
  }
  auto fused = testing::run_node(node("fusion.ngp_match"), {{"epochs", 2}, {"levels", 4}, {"log2_table", 8}}, in);
  EXPECT_TRUE(fused.output_as<MaterialField>("field"));

  auto unaware = testing::run_node(node("fusion.segments"), {}, {{"scene", f.scene}, {"gbuffers", f.g}})
                     .output_as<Segments>("segments");
  try {
    testing::run_node(node("fusion.affine_align"), {}, {{"candidates", c}, {"segments", unaware}});
    ADD_FAILURE() << "segments of a view without candidates were accepted";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("connect the candidates"), std::string::npos) << e.what();
  }
}

TEST(FusionNodes, ImportNamesTheMissingFolder) {
  Fixture f;
  try {
    testing::run_node(node("fusion.import_candidates"), {{"path", "/nonexistent/scene"}}, {{"scene", f.scene}});
    FAIL();
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scene/1_single_view_prediction"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace iif
