// clipped_emitters (ipt/clipped_emitters.h) on the lit room of ipt/lit_room_testing.h, whose view 0
// looks up at the ceiling panel (radiance 3, 2.5, 2): read as LDR at an exposure that clips the
// panel it is listed, at one that does not it is not, a bracket among clipped views does not
// change that, and HDR input lists nothing.
#include "ipt/clipped_emitters.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <vector>

#include "ipt/lit_room_testing.h"

using namespace iif;
using namespace iif::ipt;

namespace {

const test_support::LitRoom& room() {
  static const test_support::LitRoom r;
  return r;
}

// The room's images as LDR at exposure e (kept: the tests take references).
const Scene& as_ldr(float exposure) {
  static std::vector<std::unique_ptr<Scene>> keep;
  keep.push_back(test_support::ldr_copy(room(), exposure));
  return *keep.back();
}

// What the refinement's gate asks: the clipped emitters from the views' observations.
std::vector<ClippedEmitter> clipped(const Scene& scene, const GBuffers& gb, double min_fraction = 0.5) {
  return clipped_emitters(scene.mesh, observe_triangles(scene, gb, MonotoneCrf()), room().truth, min_fraction);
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

// A second exposure of view 0 at a quarter (a bracket) reads the panel below the clip; most of
// the panel's pixels over the three views still clip, so it is listed (the solve does not get a
// light right from a few short frames: clipped_emitters.h).
TEST(ClippedEmitters, AFewShortFramesDoNotMeasureALight) {
  static Scene bracketed;
  static GBuffers gb;
  if (bracketed.views.empty()) {
    bracketed.mesh = room().scene.mesh;
    bracketed.ldr = true;
    for (float e : {1.0f, 1.0f, 0.25f}) {  // view 0 twice at exposure 1, then its bracket
      View v = room().scene.views[0];
      for (float& x : v.image.data) x = std::clamp(x * e, 0.0f, 1.0f);
      bracketed.views.push_back(std::move(v));
    }
    gb.views = {room().gbuffers.views[0], room().gbuffers.views[0], room().gbuffers.views[0]};
  }
  const auto c = clipped(bracketed, gb);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].clipped * 3, c[0].pixels * 2);  // the two exposure-1 views clip, the bracket does not
}

TEST(ClippedEmitters, HdrInputHasNoClip) {
  EXPECT_TRUE(clipped(room().scene, room().gbuffers, 0.0).empty());
}
