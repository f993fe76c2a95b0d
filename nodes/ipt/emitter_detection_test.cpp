#include "ipt/emitter_detection.h"

#include <gtest/gtest.h>

using namespace iif;
using namespace iif::ipt;

namespace {

// Two triangles; a 4x1 view whose pixels 0-1 hit triangle 0 and 2-3 hit triangle 1.
struct Fixture {
  Scene scene;
  GBuffers gb;
  Fixture(bool ldr, float tri0, float tri1) {
    scene.ldr = ldr;
    scene.mesh.positions = {Vec3f(0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
    scene.mesh.triangles = {{0, 1, 2}, {0, 2, 1}};
    scene.mesh.object_id = {0, 1};
    scene.mesh.object_names = {"a", "b"};
    View v;
    v.image = Image(4, 1, 3, 0.0f);
    for (int x = 0; x < 4; ++x)
      for (int c = 0; c < 3; ++c) v.image.at(x, 0, c) = x < 2 ? tri0 : tri1;
    scene.views.push_back(v);
    GBuffer g;
    g.width = 4, g.height = 1;
    for (int x = 0; x < 4; ++x) {
      GSample s;
      s.prim = x < 2 ? 0 : 1;
      s.object = s.prim;
      g.samples.push_back(s);
    }
    gb.views.push_back(g);
  }
};

}  // namespace

TEST(EmitterDetection, SaturatedLdrTrianglesOnly) {
  Fixture f(true, 1.0f, 0.8f);
  auto obs = observe_triangles(f.scene, f.gb, MonotoneCrf::gamma(2.2f));
  EXPECT_EQ(obs.count[0], 2u);
  auto d = detect_emitters(f.scene, obs, DetectionOptions{});
  ASSERT_EQ(d.triangles.size(), 1u);
  EXPECT_EQ(d.triangles[0], 0u);
  EXPECT_NEAR(d.initial_radiance[0].x, 1.0f, 1e-6f);  // inverse CRF(1) / exposure 1
}

// Stress: emitters too dim to saturate are not detected (the lighting node then warns and skips).
TEST(EmitterDetection, TooDimEmittersAreNotDetected) {
  Fixture f(true, 0.95f, 0.3f);
  auto d = detect_emitters(f.scene, observe_triangles(f.scene, f.gb, MonotoneCrf::gamma(2.2f)), DetectionOptions{});
  EXPECT_TRUE(d.triangles.empty());
}

TEST(EmitterDetection, HdrUsesTheRadianceThreshold) {
  Fixture f(false, 0.5f, 12.0f);
  DetectionOptions o;
  o.hdr_threshold = 2.0f;
  auto d = detect_emitters(f.scene, observe_triangles(f.scene, f.gb, MonotoneCrf()), o);
  ASSERT_EQ(d.triangles.size(), 1u);
  EXPECT_EQ(d.triangles[0], 1u);
  EXPECT_FLOAT_EQ(d.initial_radiance[0].y, 12.0f);
}
