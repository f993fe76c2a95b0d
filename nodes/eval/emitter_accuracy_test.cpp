#include "eval/emitter_accuracy.h"

#include <gtest/gtest.h>

#include <cmath>

namespace iif {
namespace {

// Three objects: "panel" (triangles 0, 1: a unit square, area 0.5 each), "lamp" (triangle 2,
// area 2) and "wall" (triangle 3, area 0.5).
Mesh three_objects() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {2, 0, 1}, {0, 2, 1}, {0, 0, 2}, {1, 0, 2}, {0, 1, 2}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  m.object_id = {0, 0, 1, 2};
  m.object_names = {"panel", "lamp", "wall"};
  return m;
}

TEST(EmitterAccuracy, IdenticalSetsArePerfect) {
  Mesh m = three_objects();
  Emitters e{{0, 1, 2}, {{2, 4, 8}, {2, 4, 8}, {1, 1, 1}}};
  EmitterAccuracy a = emitter_accuracy(m, e, e);
  EXPECT_DOUBLE_EQ(a.power_ratio, 1);
  EXPECT_DOUBLE_EQ(a.log_power_rmse, 0);
  EXPECT_DOUBLE_EQ(a.area_recall, 1);
  EXPECT_DOUBLE_EQ(a.power_precision, 1);
  ASSERT_EQ(a.objects.size(), 2u);
  EXPECT_EQ(a.objects[0].name, "panel");
  EXPECT_NEAR(a.objects[0].reference_power[2], 8.0, 1e-6);  // 2 triangles x 0.5 x 8
  EXPECT_NEAR(a.objects[1].reference_power[0], 2.0, 1e-6);  // area 2 x 1
}

TEST(EmitterAccuracy, RatiosRecallAndPrecisionMatchHandComputation) {
  Mesh m = three_objects();
  // Reference: the panel at (2, 4, 8) on both halves, the lamp at 1.
  Emitters ref{{0, 1, 2}, {{2, 4, 8}, {2, 4, 8}, {1, 1, 1}}};
  // Solved: one half of the panel at (4, 4, 4) (power 2, 2, 2 vs 2, 4, 8), the lamp twice too
  // bright, and the wall (not an emitter) at 1.
  Emitters sol{{0, 2, 3}, {{4, 4, 4}, {2, 2, 2}, {1, 1, 1}}};
  EmitterAccuracy a = emitter_accuracy(m, sol, ref);
  ASSERT_EQ(a.objects.size(), 3u);
  auto panel = a.objects[0].power_ratio();
  EXPECT_NEAR(panel[0], 1.0, 1e-9);
  EXPECT_NEAR(panel[1], 0.5, 1e-9);
  EXPECT_NEAR(panel[2], 0.25, 1e-9);
  EXPECT_NEAR(a.objects[1].luminance_ratio(), 2.0, 1e-9);
  EXPECT_TRUE(std::isinf(a.objects[2].luminance_ratio()));
  EXPECT_EQ(a.spurious_objects, 1u);
  EXPECT_EQ(a.missed_objects, 0u);
  // Recall: area 0.5 of the panel + 2 of the lamp out of 3.
  EXPECT_NEAR(a.area_recall, 2.5 / 3.0, 1e-9);
  // Luminance powers: panel solved 2, lamp 4, wall 0.5 -> precision 6 / 6.5.
  EXPECT_NEAR(a.power_precision, 6.0 / 6.5, 1e-6);
  const double ref_lum = 0.2126 * 2 + 0.7152 * 4 + 0.0722 * 8 + 2.0;
  EXPECT_NEAR(a.power_ratio, 6.5 / ref_lum, 1e-6);
  const double l = std::log(2.0);  // panel: ln 1, ln 0.5, ln 0.25; lamp: ln 2 three times
  EXPECT_NEAR(a.log_power_rmse, std::sqrt((0 + l * l + 4 * l * l + 3 * l * l) / 6), 1e-9);
}

TEST(EmitterAccuracy, MissedObjectCountsAndIsBoundedInTheLogError) {
  Mesh m = three_objects();
  Emitters ref{{2}, {{1, 1, 1}}};
  EmitterAccuracy a = emitter_accuracy(m, Emitters{}, ref);
  EXPECT_EQ(a.missed_objects, 1u);
  EXPECT_DOUBLE_EQ(a.power_ratio, 0);
  EXPECT_DOUBLE_EQ(a.area_recall, 0);
  EXPECT_NEAR(a.log_power_rmse, -std::log(1e-3), 1e-9);
}

TEST(EmitterAccuracy, TriangleOutsideTheMeshThrows) {
  Mesh m = three_objects();
  EXPECT_THROW(emitter_accuracy(m, Emitters{{9}, {{1, 1, 1}}}, Emitters{}), std::invalid_argument);
  EXPECT_THROW(emitter_accuracy(m, Emitters{{0, 1}, {{1, 1, 1}}}, Emitters{}), std::invalid_argument);
}

}  // namespace
}  // namespace iif
