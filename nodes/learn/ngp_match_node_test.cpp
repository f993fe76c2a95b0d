// The fusion.ngp_match node end to end on a small procedural room (Embree rays, real G-buffers):
// outputs, metrics, progress, the optional alignment input, both ray modes, bad inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"
#include "fusion/alignment.h"
#include "fusion/candidates.h"
#include "fusion/material_field.h"
#include "fusion/segments.h"
#include "iif/registry.h"
#include "iif/testing.h"
#include "render/gbuffer.h"
#include "render/test_meshes.h"

namespace iif {
namespace {

struct Inputs {
  std::shared_ptr<Scene> scene;
  std::shared_ptr<GBuffers> gbufs;
  std::shared_ptr<Candidates> cands;
  std::shared_ptr<Segments> segs;
};

Inputs make_inputs(int K) {
  Inputs in;
  in.scene = std::make_shared<Scene>();
  in.scene->mesh = test_meshes::make_room(3);
  for (int v = 0; v < 2; ++v) {
    View view;
    view.name = "00" + std::to_string(v) + "_0001";
    view.camera = test_meshes::look_at({0.5f * v, 0, -3}, {0, 0.3f, 0}, {0, -1, 0}, 24, 16, 1.2f);
    in.scene->views.push_back(view);
  }
  RayScene rays(in.scene->mesh);
  in.gbufs = std::make_shared<GBuffers>();
  for (const auto& v : in.scene->views) in.gbufs->views.push_back(render_gbuffer(rays, v.camera, 1, false, 0));
  // Segments: (view, object) of the pixel-centre hit.
  in.segs = std::make_shared<Segments>();
  in.cands = std::make_shared<Candidates>();
  in.cands->K = K;
  Pcg32 rng(3, 3);
  for (size_t v = 0; v < in.scene->views.size(); ++v) {
    const GBuffer& g = in.gbufs->views[v];
    std::vector<int32_t> ps(size_t(g.width) * g.height, -1);
    std::map<int, int> seg_of_object;
    for (int p = 0; p < g.width * g.height; ++p) {
      const GSample& s = g.samples[p];
      if (!s.valid()) continue;
      auto it = seg_of_object.find(s.object);
      if (it == seg_of_object.end()) {
        it = seg_of_object.emplace(s.object, int(in.segs->segments.size())).first;
        in.segs->segments.push_back({int32_t(v), s.object, 0});
      }
      ps[p] = it->second;
      ++in.segs->segments[it->second].pixels;
    }
    in.segs->pixel_segment.push_back(ps);
    Candidates::PerView pv;
    pv.width = g.width;
    pv.height = g.height;
    pv.data.resize(size_t(K) * g.width * g.height * 5);
    for (auto& b : pv.data) b = uint8_t(rng.next_u32() & 0xff);
    in.cands->views.push_back(std::move(pv));
  }
  return in;
}

const nlohmann::json kSmall = {{"levels", 4}, {"log2_table", 10}, {"epochs", 2}, {"batch", 128}};

TEST(NgpMatchNode, TrainsAndPublishes) {
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("fusion.ngp_match");
  ASSERT_NE(def, nullptr);
  Inputs in = make_inputs(3);
  // Both ray modes, and jittered rays with the footprint-averaged prediction (4 sub-rays).
  for (const auto& [mode, footprint] : {std::pair{"jittered", 1}, {"centre", 1}, {"jittered", 4}}) {
    nlohmann::json p = kSmall;
    p["rays"] = mode;
    p["footprint_samples"] = footprint;
    auto r = testing::run_node(*def, p,
                               {{"scene", in.scene}, {"gbuffers", in.gbufs}, {"candidates", in.cands}, {"segments", in.segs}});
    auto field = r.output_as<MaterialField>("field");
    auto al = r.output_as<Alignment>("alignment");
    EXPECT_EQ(field->kind(), "ngp");
    EXPECT_EQ(al->S, int(in.segs->size()));
    EXPECT_EQ(al->K, 3);
    EXPECT_GT(r.metrics.at("training_pixels"), 300);
    EXPECT_GT(r.metrics.at("steps"), 0);
    EXPECT_TRUE(std::isfinite(r.metrics.at("loss")));
    EXPECT_GT(r.metrics.at("rays_per_second"), 0);
    EXPECT_DOUBLE_EQ(r.last_progress, 1.0);
    // Query at pixel-centre hits: in range.
    std::vector<Vec3f> pts;
    for (const auto& s : in.gbufs->views[0].samples)
      if (s.valid()) pts.push_back(s.position);
    std::vector<MaterialSample> ms(pts.size());
    field->query(0, pts.data(), nullptr, pts.size(), ms.data());
    for (const auto& m : ms) {
      ASSERT_GE(m.roughness, 0.02f);
      ASSERT_LE(m.albedo.x, 1.0f);
      ASSERT_GE(m.albedo_scale.y, 0.01f);
    }
  }
}

TEST(NgpMatchNode, UsesTheInitialAlignmentAndRejectsMismatches) {
  Registry reg = Registry::with_builtins();
  const NodeDef* def = reg.find_node("fusion.ngp_match");
  ASSERT_NE(def, nullptr);
  Inputs in = make_inputs(2);
  auto init = std::make_shared<Alignment>(Alignment::identity(int(in.segs->size()), 2));
  init->albedo[0] = 0.5f;  // frozen: comes out unchanged
  nlohmann::json p = kSmall;
  p["learn_alignment"] = false;
  auto r = testing::run_node(*def, p,
                             {{"scene", in.scene}, {"gbuffers", in.gbufs}, {"candidates", in.cands},
                              {"segments", in.segs}, {"alignment", init}});
  EXPECT_EQ(r.output_as<Alignment>("alignment")->albedo, init->albedo);
  auto wrong = std::make_shared<Alignment>(Alignment::identity(int(in.segs->size()) + 1, 2));
  EXPECT_THROW(testing::run_node(*def, kSmall,
                                 {{"scene", in.scene}, {"gbuffers", in.gbufs}, {"candidates", in.cands},
                                  {"segments", in.segs}, {"alignment", wrong}}),
               NodeError);
}

}  // namespace
}  // namespace iif
