// ipt/brackets.h and scene/brackets.h: which views are exposure brackets, and which of their pixels read a light. On
// the lit room of ipt/lit_room_testing.h with view 0 repeated four stops short.
#include "ipt/brackets.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include "ipt/lit_room_testing.h"

using namespace iif;
using namespace iif::ipt;

namespace {

const test_support::LitRoom& room() { return test_support::shared_lit_room(); }

// A scene of LDR views at the given exposures (no images: only the exposures matter).
std::unique_ptr<Scene> at_exposures(std::initializer_list<float> exposures, bool ldr = true) {
  auto s = std::make_unique<Scene>();
  s->ldr = ldr;
  for (float e : exposures) {
    View v;
    v.exposure = e;
    s->views.push_back(std::move(v));
  }
  return s;
}

}  // namespace

TEST(Brackets, AViewThreeStopsUnderTheMedianIsABracket) {
  const auto scene = at_exposures({1.0f, 1.0f, 0.125f, 0.25f});  // median 1
  const Scene& s = *scene;
  EXPECT_FLOAT_EQ(median_exposure(s), 1.0f);
  EXPECT_EQ(normal_views(s), (std::vector<uint8_t>{1, 1, 0, 1}));  // 1/4 is two stops: no bracket
  EXPECT_EQ(bracket_views(s), (std::vector<uint8_t>{0, 0, 1, 0}));  // the fusion's flags (scene/brackets.h)
  EXPECT_TRUE(is_bracket(s, 2, 1.0f));
  EXPECT_FALSE(is_bracket(s, 3, 1.0f));
  EXPECT_FALSE(is_bracket(s, 4, 1.0f));  // past the last view
  // The flags combine with others (a held-out view) and grow to the scene's views.
  EXPECT_EQ(without_brackets(s, {0, 1}), (std::vector<uint8_t>{0, 1, 0, 1}));
}

TEST(Brackets, NoBracketMeansEveryViewIsOn) {
  EXPECT_TRUE(normal_views(*at_exposures({1.0f, 0.5f, 0.2f})).empty());        // under 3 stops from the median 0.5
  EXPECT_TRUE(normal_views(*at_exposures({1.0f, 1.0f, 0.01f}, false)).empty());  // HDR has no clip to bracket
  EXPECT_TRUE(bracket_views(*at_exposures({1.0f, 1.0f, 0.01f}, false)).empty());
  EXPECT_EQ(without_brackets(*at_exposures({1.0f}), {1, 0}), (std::vector<uint8_t>{1, 0}));
  EXPECT_FLOAT_EQ(median_exposure(Scene{}), 1.0f);
}

TEST(Brackets, ReadingsAreTheBracketsInteriorPixelsOfTheLight) {
  const test_support::BracketedRoom b(room());
  const auto flags = test_support::panel_flags(room());
  const PixelSelection r = emitter_readings(*b.scene, b.gbuffers, flags, 1);
  ASSERT_FALSE(r.pixels.empty());
  EXPECT_LT(r.pixels.size(), r.valid_hits);  // the panel's edge pixels are not readings
  const GBuffer& g = b.gbuffers.views[3];
  for (const TrainingPixel& p : r.pixels) {
    EXPECT_EQ(p.view, 3u) << "only the bracket reads";
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) EXPECT_TRUE(flags[size_t(g.at(p.x + dx, p.y + dy).prim)]);
  }
  // valid_hits: every pixel-centre hit of the bracket on the panel.
  size_t hits = 0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) hits += g.at(x, y).valid() && flags[size_t(g.at(x, y).prim)];
  // The border rows and columns are never readings (no full neighbourhood) and are not counted.
  EXPECT_LE(r.valid_hits, hits);
  // On the training grid of stride 2: a subset, every pixel on it.
  const PixelSelection r2 = emitter_readings(*b.scene, b.gbuffers, flags, 2);
  EXPECT_LT(r2.pixels.size(), r.pixels.size());
  for (const TrainingPixel& p : r2.pixels) {
    EXPECT_EQ(p.x % 2, 1);
    EXPECT_EQ(p.y % 2, 1);
  }
  // A wider margin keeps fewer; the HDR room has no bracket.
  EXPECT_LE(emitter_readings(*b.scene, b.gbuffers, flags, 1, 2).pixels.size(), r.pixels.size());
  EXPECT_TRUE(emitter_readings(room().scene, room().gbuffers, flags, 1).pixels.empty());
}

TEST(Brackets, AReadingWeighsAsReadAtTheMedianExposure) {
  EXPECT_FLOAT_EQ(reading_weight(1.0f, 1.0f / 16), 256.0f);
  EXPECT_FLOAT_EQ(reading_weight(0.5f, 0.5f), 1.0f);
  EXPECT_FLOAT_EQ(reading_weight(1.0f, 0.0f), 1.0f);  // no exposure: no scaling
}
