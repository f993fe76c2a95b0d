#include "ipt/emitter_detection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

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

// Three views at exposure 1 see triangle 0 clipped (a light) and triangle 1 at 0.8; a fourth,
// 6 stops darker (a bracket), reads the light below the clip. Averaged with it, the light's mean
// pixel falls under 0.99; the normal views decide, so it stays detected.
TEST(EmitterDetection, ABracketViewDoesNotHideALight) {
  const MonotoneCrf crf = MonotoneCrf::gamma(2.2f);
  auto with_bracket = [&](float stops) {
    Fixture f(true, 1.0f, 0.8f);
    for (int i = 0; i < 2; ++i) {
      f.scene.views.push_back(f.scene.views[0]);
      f.gb.views.push_back(f.gb.views[0]);
    }
    View dark = f.scene.views[0];
    dark.exposure = std::pow(2.0f, -stops);
    const float light = 4.0f;  // the light's radiance: clipped at exposure 1, 4 / 64 at 6 stops under
    for (int x = 0; x < 4; ++x)
      for (int c = 0; c < 3; ++c)
        dark.image.at(x, 0, c) = crf.apply(c, std::min(1.0f, dark.exposure * (x < 2 ? light : crf.inverse(c, 0.8f))));
    f.scene.views.push_back(dark);
    f.gb.views.push_back(f.gb.views[0]);
    const auto obs = observe_triangles(f.scene, f.gb, crf);
    if (stops >= 3) {  // a bracket: left out of the mean where the normal views see the triangle
      EXPECT_FLOAT_EQ(obs.mean_pixel[0].x, 1.0f);  // with it: (3 + crf(4 / 64) = 0.28) / 4 = 0.82
      EXPECT_FLOAT_EQ(obs.mean_pixel[1].x, 0.8f);
    }
    return detect_emitters(f.scene, obs, DetectionOptions{});
  };
  const auto d = with_bracket(6.0f);
  ASSERT_EQ(d.triangles.size(), 1u);
  EXPECT_EQ(d.triangles[0], 0u);
  // 2 stops under is no bracket (auto-exposure varies that much): read as is, the light's dark
  // pixels (crf(4/4) = 1) are clipped anyway; at 2 stops the rule is not needed and not applied.
  EXPECT_EQ(with_bracket(2.0f).triangles.size(), 1u);
}

// Brackets alone judge only what no normal view sees. Triangle 1 (radiance 0.75) is seen unclipped
// by one view at exposure 1 (2 stops under the median, 4: no bracket) and by 20 brackets, in which
// it would clip at the median exposure: the normal view decides, no emitter (a spot-lit object
// that auto-exposure keeps under the clip). Triangle 0, a light only the brackets see, is judged
// by them: detected.
TEST(EmitterDetection, BracketsJudgeOnlyWhatNoNormalViewSees) {
  const MonotoneCrf crf = MonotoneCrf::gamma(2.2f);
  Fixture f(true, 0.0f, 0.0f);
  const GBuffer both = f.gb.views[0];
  auto add = [&](float exposure, bool see0, bool see1) {
    View v = f.scene.views[0];
    v.exposure = exposure;
    GBuffer g = both;
    for (int x = 0; x < 4; ++x) {
      const bool light = x < 2;
      if (!(light ? see0 : see1)) g.samples[size_t(x)].prim = -1;
      for (int c = 0; c < 3; ++c) v.image.at(x, 0, c) = crf.apply(c, std::min(1.0f, exposure * (light ? 8.0f : 0.75f)));
    }
    f.scene.views.push_back(v);
    f.gb.views.push_back(g);
  };
  f.scene.views.clear();
  f.gb.views.clear();
  for (int i = 0; i < 25; ++i) add(4.0f, false, false);  // the median exposure: 4
  add(1.0f, false, true);
  for (int i = 0; i < 20; ++i) add(4.0f / 64, true, true);
  const auto obs = observe_triangles(f.scene, f.gb, crf);
  EXPECT_NEAR(obs.mean_pixel[1].x, crf.apply(0, 0.75f), 1e-6f);
  const auto d = detect_emitters(f.scene, obs, DetectionOptions{});
  ASSERT_EQ(d.triangles.size(), 1u);
  EXPECT_EQ(d.triangles[0], 0u);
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

// Growing: unobserved triangles of the detected emitter's object that share a vertex with it
// (also through another unobserved one) join; an observed unsaturated neighbour, an unobserved
// triangle of another object and an unobserved triangle that touches nothing detected do not.
TEST(EmitterDetection, GrowsIntoUnobservedNeighboursOfTheSameObject) {
  Fixture f(true, 1.0f, 0.5f);  // triangle 0 saturated (pixels 0-1), triangle 1 dim (pixels 2-3)
  Mesh& m = f.scene.mesh;
  // Vertices 0..8; triangle 0 = {0,1,2}, 1 = {0,2,1} as in the fixture (object a, b).
  for (int i = 0; i < 6; ++i) m.positions.push_back(Vec3f(float(i), 1, 0));
  m.triangles.push_back({2, 3, 4});  // 2: object a, shares vertex 2 with triangle 0, unobserved -> grown
  m.triangles.push_back({4, 5, 6});  // 3: object a, touches only triangle 2 -> grown transitively
  m.triangles.push_back({1, 7, 8});  // 4: object b, shares vertex 1 with triangle 0 -> not (other object)
  m.triangles.push_back({7, 8, 5});  // 5: object c -> not
  m.object_id = {0, 1, 0, 0, 1, 2};
  m.object_names = {"a", "b", "c"};
  auto obs = observe_triangles(f.scene, f.gb, MonotoneCrf::gamma(2.2f));
  auto d = detect_emitters(f.scene, obs, DetectionOptions{});
  ASSERT_EQ(d.triangles, std::vector<uint32_t>{0u});
  EXPECT_EQ(grow_unobserved(f.scene, obs, d.triangles), (std::vector<uint32_t>{2u, 3u}));
  // From an observed non-emitter of object b nothing unobserved of b is reachable but triangle 4.
  EXPECT_EQ(grow_unobserved(f.scene, obs, {1u}), std::vector<uint32_t>{4u});
  EXPECT_TRUE(grow_unobserved(f.scene, obs, {}).empty());
}

// Object consistency: a saturated triangle that holds a small share of its object's observed
// pixels (a highlight) is dropped; a saturated object is kept; 0 disables the rule.
TEST(EmitterDetection, MinObjectFractionDropsHighlightsOfDarkObjects) {
  // Pixel 0 hits triangle 0 (object a, saturated); pixels 1-3 hit triangle 1 (object a, dark):
  // a's saturated share is 1/4. Make triangle 1 belong to object a.
  Fixture f(true, 1.0f, 0.2f);
  f.scene.mesh.object_id = {0, 0};
  for (int x = 0; x < 4; ++x) {
    for (int c = 0; c < 3; ++c) f.scene.views[0].image.at(x, 0, c) = x < 1 ? 1.0f : 0.2f;
    f.gb.views[0].samples[size_t(x)].prim = x < 1 ? 0 : 1;
  }
  auto obs = observe_triangles(f.scene, f.gb, MonotoneCrf::gamma(2.2f));
  DetectionOptions o;
  EXPECT_EQ(detect_emitters(f.scene, obs, o).triangles.size(), 1u);  // rule off
  o.min_object_fraction = 0.2f;                                      // 1/4 >= 0.2: kept
  EXPECT_EQ(detect_emitters(f.scene, obs, o).triangles.size(), 1u);
  o.min_object_fraction = 0.5f;                                      // 1/4 < 0.5: dropped
  auto d = detect_emitters(f.scene, obs, o);
  EXPECT_TRUE(d.triangles.empty());
  EXPECT_EQ(d.rejected_inconsistent, 1u);

  // The same pixels on two objects: the saturated one is its object's only triangle, kept.
  f.scene.mesh.object_id = {0, 1};
  d = detect_emitters(f.scene, observe_triangles(f.scene, f.gb, MonotoneCrf::gamma(2.2f)), o);
  ASSERT_EQ(d.triangles.size(), 1u);
  EXPECT_EQ(d.triangles[0], 0u);
  EXPECT_EQ(d.rejected_inconsistent, 0u);
}
