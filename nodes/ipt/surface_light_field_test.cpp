#include "ipt/surface_light_field.h"

#include <gtest/gtest.h>

#include "ipt/lit_room_testing.h"

using namespace iif;
using namespace iif::ipt;

TEST(SurfaceLightField, VoxelMeanAndNeighbourFallback) {
  // Cube [0, 4)^3 at resolution 4: unit voxels.
  std::vector<Vec3f> p{{0.5f, 0.5f, 0.5f}, {0.6f, 0.4f, 0.5f}, {2.5f, 2.5f, 2.5f}};
  std::vector<Vec3f> r{{1, 2, 3}, {3, 2, 1}, {10, 0, 0}};
  auto f = SurfaceLightField::from_points(p, r, 4, Vec3f(0), 4);
  EXPECT_EQ(f->voxels(), 2u);
  Vec3f a = f->lookup({0.1f, 0.9f, 0.2f});
  EXPECT_FLOAT_EQ(a.x, 2);  // values are stored in half floats: exact for these
  EXPECT_FLOAT_EQ(a.y, 2);
  EXPECT_FLOAT_EQ(a.z, 2);
  // (1.5, 1.5, 1.5) is empty but touches both occupied voxels: their mean.
  Vec3f b = f->lookup({1.5f, 1.5f, 1.5f});
  EXPECT_FLOAT_EQ(b.x, 6);
  EXPECT_FLOAT_EQ(b.y, 1);
  // Far from everything, and outside the cube: 0.
  EXPECT_EQ(f->lookup({3.5f, 0.5f, 0.5f}).x, 0);
  EXPECT_EQ(f->lookup({-1, 0, 0}).x, 0);
}

TEST(SurfaceLightField, SaturatedChannelsAreLowerBoundsNotReadings) {
  // One voxel, three readings. Red: unclipped 2 and 4, clipped 1 (a brighter view at a longer
  // exposure): the mean of the unclipped, 3. Green: clipped 1 and 1.5 only: the tightest bound,
  // 1.5. Blue: no clipping, the plain mean.
  std::vector<Vec3f> p{{0.5f, 0.5f, 0.5f}, {0.5f, 0.6f, 0.5f}, {0.4f, 0.5f, 0.5f}};
  std::vector<Vec3f> r{{2, 1, 1}, {4, 1.5f, 2}, {1, 1, 3}};
  std::vector<uint8_t> clipped{0b010, 0b010, 0b011};
  SlfBuildStats st;
  auto f = SurfaceLightField::from_points(p, r, 4, Vec3f(0), 4, &clipped, &st);
  Vec3f v = f->lookup(p[0]);
  EXPECT_FLOAT_EQ(v.x, 3);
  EXPECT_FLOAT_EQ(v.y, 1.5f);
  EXPECT_FLOAT_EQ(v.z, 2);
  EXPECT_EQ(st.readings, 9u);
  EXPECT_EQ(st.clipped_readings, 4u);
  EXPECT_EQ(st.channels, 3u);
  EXPECT_EQ(st.clipped_only_channels, 1u);
  // Without masks every reading counts (HDR, and the old behaviour).
  auto g = SurfaceLightField::from_points(p, r, 4, Vec3f(0), 4);
  EXPECT_NEAR(g->lookup(p[0]).x, 7.0f / 3, 2e-3);  // stored as half
  std::vector<uint8_t> short_mask{0};
  EXPECT_THROW(SurfaceLightField::from_points(p, r, 4, Vec3f(0), 4, &short_mask), std::invalid_argument);
}

TEST(ClippedChannels, PerChannelAtTheSaturationLevel) {
  EXPECT_EQ(clipped_channels({0.5f, 0.5f, 0.5f}), 0);
  EXPECT_EQ(clipped_channels({1.0f, 0.2f, kSaturatedPixel}), 0b101);
  EXPECT_EQ(clipped_channels({0.98f, 1.0f, 0.0f}), 0b010);
}

TEST(SurfaceLightField, SerialisationRoundTrip) {
  std::vector<Vec3f> p, r;
  for (int i = 0; i < 500; ++i) {
    p.push_back(Vec3f(float(i % 7), float(i % 11), float(i % 13)) * 0.3f);
    r.push_back(Vec3f(float(i), 1, 2));
  }
  auto f = SurfaceLightField::from_points(p, r, 64, Vec3f(-0.1f), 4.2f);
  Writer w;
  f->serialize(w);
  Reader rd(w.buffer());
  auto g = SurfaceLightField::deserialize(rd);
  EXPECT_EQ(g->voxels(), f->voxels());
  for (size_t i = 0; i < p.size(); ++i) EXPECT_EQ(g->lookup(p[i]), f->lookup(p[i]));
  EXPECT_EQ(g->content_hash(), f->content_hash());
  // Truncated data is an error, never a crash.
  Reader bad(w.buffer().data(), w.buffer().size() / 2);
  EXPECT_THROW(SurfaceLightField::deserialize(bad), FormatError);
}

TEST(ObservedRadiance, LdrInvertsCrfAndExposure) {
  Scene s;
  s.ldr = true;
  View v;
  v.image = Image(1, 1, 3, 0.5f);
  v.exposure = 2;
  MonotoneCrf crf = MonotoneCrf::gamma(2.2f);
  Vec3f r = observed_radiance(s, v, 0, 0, crf);
  EXPECT_NEAR(r.x, crf.inverse(0, 0.5f) / 2, 1e-6f);
  s.ldr = false;
  EXPECT_FLOAT_EQ(observed_radiance(s, v, 0, 0, crf).x, 0.5f);
}

// A bracket (ipt/brackets.h) reads the lights, not the surfaces: the grid built with one equals
// the grid built without it.
TEST(SurfaceLightField, LeavesTheBracketsOut) {
  const test_support::LitRoom room;
  const test_support::BracketedRoom bracketed(room);
  const auto normal = test_support::ldr_copy(room, 1.0f);
  SlfBuildStats with_stats, without_stats;
  const auto with = SurfaceLightField::build(*bracketed.scene, bracketed.gbuffers, MonotoneCrf(), 32, &with_stats);
  const auto without = SurfaceLightField::build(*normal, room.gbuffers, MonotoneCrf(), 32, &without_stats);
  EXPECT_EQ(with_stats.readings, without_stats.readings);
  const GBuffer& g = room.gbuffers.views[0];
  size_t compared = 0;
  for (const GSample& s : g.samples) {
    if (!s.valid()) continue;
    bool seen_a = false, seen_b = false;
    const Vec3f a = with->lookup(s.position, seen_a), b = without->lookup(s.position, seen_b);
    EXPECT_EQ(seen_a, seen_b);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(a[c], b[c]);
    ++compared;
  }
  EXPECT_GT(compared, 100u);
}
