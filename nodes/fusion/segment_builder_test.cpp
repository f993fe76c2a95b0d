#include "fusion/segment_builder.h"

#include <gtest/gtest.h>

namespace iif {
namespace {

TEST(SegmentBuilder, ViewMajorObjectAscending) {
  Segments s = build_segments({{2, 2, -1, 0}, {-1, -1, -1, -1}, {5, 0, 5, 5}});
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s.segments[0].view, 0);
  EXPECT_EQ(s.segments[0].object, 0);
  EXPECT_EQ(s.segments[1].object, 2);
  EXPECT_EQ(s.segments[1].pixels, 2);
  EXPECT_EQ(s.segments[2].view, 2);
  EXPECT_EQ(s.segments[3].object, 5);
  EXPECT_EQ(s.segments[3].pixels, 3);
  EXPECT_EQ(s.pixel_segment[0], (std::vector<int32_t>{1, 1, -1, 0}));
  EXPECT_EQ(s.pixel_segment[1], (std::vector<int32_t>{-1, -1, -1, -1}));
  EXPECT_EQ(s.pixel_segment[2], (std::vector<int32_t>{3, 2, 3, 3}));
}

TEST(SegmentBuilder, PixelObjectsPreferSegmentationThenGBuffer) {
  View v;
  v.name = "000_0001";
  v.camera.width = 2;
  v.camera.height = 1;
  GBuffer g;
  g.width = 2, g.height = 1, g.spp = 3;
  g.samples.resize(6);
  g.samples[0] = {Vec3f(), Vec3f(), 1, 4};  // pixel 0: objects 4, 7, 7 -> 7
  g.samples[1] = {Vec3f(), Vec3f(), 1, 7};
  g.samples[2] = {Vec3f(), Vec3f(), 1, 7};
  g.samples[3] = {Vec3f(), Vec3f(), -1, 3};  // pixel 1: miss, 9, 2 -> tie -> 2
  g.samples[4] = {Vec3f(), Vec3f(), 1, 9};
  g.samples[5] = {Vec3f(), Vec3f(), 1, 2};
  EXPECT_EQ(pixel_objects(v, &g), (std::vector<int32_t>{7, 2}));
  v.object_index = {1, -1};
  EXPECT_EQ(pixel_objects(v, &g), (std::vector<int32_t>{1, -1}));
  v.object_index = {1};
  EXPECT_THROW(pixel_objects(v, &g), std::invalid_argument);
  v.object_index.clear();
  EXPECT_THROW(pixel_objects(v, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace iif
