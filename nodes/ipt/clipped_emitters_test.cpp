// clipped_emitters (ipt/clipped_emitters.h) on the lit room of ipt/lit_room_testing.h, whose view 0
// looks up at the ceiling panel (radiance 3, 2.5, 2): read as LDR at an exposure that clips the
// panel it is listed, at one that does not it is not, a short frame among clipped views does not
// change that unless it is a bracket that reads the panel (ipt/brackets.h), and HDR input lists
// nothing.
#include "ipt/clipped_emitters.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <vector>

#include "ipt/brackets.h"
#include "ipt/lit_room_testing.h"

using namespace iif;
using namespace iif::ipt;

namespace {

const test_support::LitRoom& room() { return test_support::shared_lit_room(); }

// The room's images as LDR at exposure e (kept: the tests take references).
const Scene& as_ldr(float exposure) {
  static std::vector<std::unique_ptr<Scene>> keep;
  keep.push_back(test_support::ldr_copy(room(), exposure));
  return *keep.back();
}

// What the refinement's gate asks: the clipped emitters from the views' observations.
std::vector<ClippedEmitter> clipped(const Scene& scene, const GBuffers& gb, double min_fraction = 0.5) {
  return clipped_emitters(scene, gb, observe_triangles(scene, gb, MonotoneCrf()), room().truth, min_fraction);
}

}  // namespace

TEST(ClippedEmitters, ListsAPanelWhosePixelsClip) {
  const auto c = clipped(as_ldr(1.0f), room().gbuffers);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].object, test_support::kPanel);
  EXPECT_GT(c[0].pixels, 20u);  // view 0 sees the panel over many pixels
  EXPECT_EQ(c[0].clipped, c[0].pixels);
  EXPECT_FALSE(c[0].name.empty());
}

TEST(ClippedEmitters, NothingWhereTheExposureKeepsThePanelBelowTheClip) {
  // 0.25 x 3 = 0.75 < kSaturatedPixel: the panel's radiance is read, not bounded.
  EXPECT_TRUE(clipped(as_ldr(0.25f), room().gbuffers).empty());
}

TEST(ClippedEmitters, TheFractionDecides) {
  // At 0.34 the brightest channel (3 x 0.34 = 1.02) clips on every panel pixel the path tracer
  // does not render darker; a threshold above the clipped share drops it.
  const auto all = clipped(as_ldr(0.34f), room().gbuffers, 0.0);
  ASSERT_EQ(all.size(), 1u);
  const double share = double(all[0].clipped) / double(all[0].pixels);
  EXPECT_GT(share, 0.0);
  EXPECT_TRUE(clipped(as_ldr(0.34f), room().gbuffers, std::min(share + 1e-9, 1.0)).empty());
}

// View 0 of the room once per exposure, its image scaled by it (kept: the tests take references).
struct Exposures {
  Scene scene;
  GBuffers gbuffers;
  explicit Exposures(std::initializer_list<float> exposures) {
    scene.mesh = room().scene.mesh;
    scene.ldr = true;
    for (float e : exposures) {
      scene.views.push_back(test_support::exposed_view(room().scene.views[0], e));
      gbuffers.views.push_back(room().gbuffers.views[0]);
    }
  }
};

// A second exposure of view 0 at a quarter reads the panel below the clip, but two stops short
// is no bracket (ipt/brackets.h): most of the panel's pixels over the three views still clip, so
// it is listed (the solve weighs such a frame like any other: clipped_emitters.h).
TEST(ClippedEmitters, AShortFrameThatIsNoBracketMeasuresNothing) {
  static const Exposures x({1.0f, 1.0f, 0.25f});
  const auto c = clipped(x.scene, x.gbuffers);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].clipped * 3, c[0].pixels * 2);  // the two exposure-1 views clip, the short frame does not
  EXPECT_EQ(c[0].readings, 0u);
}

// Three views clip the panel and two brackets, four stops short, read it: 60 % of its pixels
// clip, yet the brackets' interior pixels measure it (the lighting solve weighs them as read at
// the median exposure), so it is not listed.
TEST(ClippedEmitters, BracketsThatReadTheLightMeasureIt) {
  static const Exposures x({1.0f, 1.0f, 1.0f, 1.0f / 16, 1.0f / 16});
  ASSERT_GE(emitter_readings(x.scene, x.gbuffers, test_support::panel_flags(room()), 1).pixels.size(), kMinReadings)
      << "premise: the brackets hold enough interior panel pixels";
  const auto all = clipped(x.scene, x.gbuffers, 0.0);
  EXPECT_TRUE(all.empty()) << "measured at any clipped fraction";
  // The same views with the brackets at two stops (no bracket) leave it bounded, and listed.
  static const Exposures short_frames({1.0f, 1.0f, 1.0f, 0.25f, 0.25f});
  const auto c = clipped(short_frames.scene, short_frames.gbuffers);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].readings, 0u);
}

// An emitter no view sees is known only through the surfaces it lights, which clip next to it in
// LDR: listed (unseen) where the panel, read below the clip, is not, unless it holds under
// kMinUnseenPowerShare of the power. HDR lists nothing.
TEST(ClippedEmitters, AnLdrEmitterNoViewSeesIsListed) {
  const Scene& scene = as_ldr(0.25f);
  const auto obs = observe_triangles(scene, room().gbuffers, MonotoneCrf());
  EmitterSet emitters;
  emitters.emitters = room().truth.emitters;
  int32_t hidden_object = -1;
  for (uint32_t t = 0; t < obs.count.size() && hidden_object < 0; ++t)
    if (!obs.count[t] && scene.mesh.object_id[t] != test_support::kPanel) hidden_object = scene.mesh.object_id[t];
  ASSERT_GE(hidden_object, 0) << "premise: the room has a surface no view sees";
  for (uint32_t t = 0; t < obs.count.size(); ++t)  // its triangles no view sees emit (the seen ones, if any, do not)
    if (scene.mesh.object_id[t] == hidden_object && !obs.count[t]) {
      emitters.emitters.triangles.push_back(t);
      emitters.emitters.radiance.push_back(Vec3f(1.0f));
    }
  auto power = [&](const Emitters& e, int32_t object) {  // area x mean radiance, one object's
    double p = 0;
    for (size_t i = 0; i < e.triangles.size(); ++i)
      if (scene.mesh.object_id[e.triangles[i]] == object)
        p += double(triangle_area(scene.mesh, e.triangles[i])) * (e.radiance[i].x + e.radiance[i].y + e.radiance[i].z) / 3.0;
    return p;
  };
  const double share =
      power(emitters.emitters, hidden_object) / (power(emitters.emitters, hidden_object) + power(emitters.emitters, test_support::kPanel));
  ASSERT_GE(share, kMinUnseenPowerShare) << "premise: the hidden light holds a real share of the power";
  const auto c = clipped_emitters(scene, room().gbuffers, obs, emitters);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].object, hidden_object);
  EXPECT_TRUE(c[0].unseen());
  EXPECT_EQ(c[0].pixels, 0u);
  EXPECT_NEAR(c[0].power_share, share, 1e-6);
  EXPECT_TRUE(clipped_emitters(room().scene, room().gbuffers, observe_triangles(room().scene, room().gbuffers, MonotoneCrf()),
                               emitters)
                  .empty());
  // The same piece, dim enough to hold just under kMinUnseenPowerShare (a never-observed piece
  // under a table): it lights only its corner, and is not listed.
  EmitterSet dim;
  dim.emitters = emitters.emitters;
  const double panel = power(dim.emitters, test_support::kPanel);
  const double target = 0.9 * kMinUnseenPowerShare / (1 - 0.9 * kMinUnseenPowerShare) * panel;
  const float scale = float(target / power(dim.emitters, hidden_object));
  for (size_t i = 0; i < dim.emitters.triangles.size(); ++i)
    if (scene.mesh.object_id[dim.emitters.triangles[i]] == hidden_object) dim.emitters.radiance[i] *= scale;
  EXPECT_TRUE(clipped_emitters(scene, room().gbuffers, obs, dim).empty());
}

// A light whose seen triangles read dim and unclipped while triangles no view sees hold much of
// its light (office's uplight, which emits from its top): it is listed for that unseen part, and
// not where the unseen triangles emit as the seen ones do.
TEST(ClippedEmitters, ALightWhoseUnseenPartHoldsItsLightIsListed) {
  const Scene& scene = as_ldr(0.25f);
  const auto obs = observe_triangles(scene, room().gbuffers, MonotoneCrf());
  std::map<int32_t, std::pair<int, int>> seen_unseen;  // per object: seen, unseen triangles
  for (uint32_t t = 0; t < obs.count.size(); ++t)
    (obs.count[t] ? seen_unseen[scene.mesh.object_id[t]].first : seen_unseen[scene.mesh.object_id[t]].second)++;
  int32_t lamp = -1;
  for (const auto& [object, n] : seen_unseen)
    if (object != test_support::kPanel && n.first > 0 && n.second > 0) lamp = object;
  ASSERT_GE(lamp, 0) << "premise: an object with seen and unseen triangles";
  EmitterSet emitters;
  emitters.emitters = room().truth.emitters;
  for (uint32_t t = 0; t < obs.count.size(); ++t)
    if (scene.mesh.object_id[t] == lamp) {
      emitters.emitters.triangles.push_back(t);
      emitters.emitters.radiance.push_back(Vec3f(obs.count[t] ? 0.05f : 2.0f));  // seen sides dim, unseen top bright
    }
  const auto c = clipped_emitters(scene, room().gbuffers, obs, emitters);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].object, lamp);
  EXPECT_FALSE(c[0].unseen()) << "its sides are seen";
  EXPECT_GT(c[0].pixels, 0u);
  EXPECT_LT(c[0].clipped, c[0].pixels / 2) << "the seen sides read below the clip";
  EXPECT_GE(c[0].unseen_share, kMinUnseenPowerShare);
  EXPECT_LE(c[0].unseen_share, c[0].power_share);
  EXPECT_NEAR(c[0].unseen_radiance / c[0].seen_radiance, 40.0, 1e-3);
  // Its unseen triangles emitting as its seen ones do (a shade's hidden inside, which the solve
  // ties to the seen part): the views read that light, nothing is listed.
  EmitterSet even;
  even.emitters = emitters.emitters;
  for (size_t i = 0; i < even.emitters.triangles.size(); ++i)
    if (scene.mesh.object_id[even.emitters.triangles[i]] == lamp) even.emitters.radiance[i] = Vec3f(2.0f);
  EXPECT_TRUE(clipped_emitters(scene, room().gbuffers, obs, even).empty());
}

TEST(ClippedEmitters, HdrInputHasNoClip) {
  EXPECT_TRUE(clipped(room().scene, room().gbuffers, 0.0).empty());
}
