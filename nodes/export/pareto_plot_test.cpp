#include "export/pareto_plot.h"

#include <gtest/gtest.h>

namespace iif {
namespace {

TEST(ParetoFront, KeepsOnlyUndominatedPoints) {
  // (seconds, psnr): b dominates d (faster and better); e is slowest but best.
  std::vector<PlotPoint> p = {{"a", 1, 20}, {"b", 2, 25}, {"c", 3, 24}, {"d", 4, 22}, {"e", 8, 30}, {"f", 2, 21}};
  auto f = pareto_front(p, true);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(p[f[0]].label, "a");
  EXPECT_EQ(p[f[1]].label, "b");
  EXPECT_EQ(p[f[2]].label, "e");
  // Minimising an error instead: lower is better.
  std::vector<PlotPoint> q = {{"a", 1, 0.5}, {"b", 2, 0.6}, {"c", 3, 0.1}};
  auto g = pareto_front(q, false);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(q[g[1]].label, "c");
}

TEST(ParetoFront, MetricDirection) {
  EXPECT_TRUE(higher_is_better("eval.albedo_psnr"));
  EXPECT_TRUE(higher_is_better("emission_iou"));
  EXPECT_FALSE(higher_is_better("roughness_l2"));
  EXPECT_FALSE(higher_is_better("crf_l2"));
}

TEST(ParetoPlot, ReadsSweepRowsAndDraws) {
  auto results = nlohmann::json::parse(R"({"rows": [
    {"name": "default", "overrides": {}, "seconds": 10, "metrics": {"eval.albedo_psnr": 25}},
    {"name": "fast", "overrides": {"fuse.epochs": 1}, "seconds": 2, "metrics": {"eval.albedo_psnr": 20}},
    {"name": "broken", "seconds": 3, "metrics": {}}]})");
  auto pts = points_from_results(results, "seconds", "albedo_psnr");
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_TRUE(pts[0].highlight);
  EXPECT_FALSE(pts[1].highlight);
  EXPECT_DOUBLE_EQ(pts[1].y, 20);
  PlotOptions o;
  o.width = 300;
  o.height = 200;
  Image img = plot_pareto(pts, o);
  ASSERT_EQ(img.width, 300);
  // Some pixels are red (the front) and some blue (the default's ring).
  int red = 0, blue = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      Vec3f c = rgb_at(img, x, y);
      red += c.x > 0.8f && c.y < 0.2f;
      blue += c.z > 0.8f && c.x < 0.2f;
    }
  EXPECT_GT(red, 50);
  EXPECT_GT(blue, 50);
}

}  // namespace
}  // namespace iif
