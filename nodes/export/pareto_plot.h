// Run time against error: the Pareto front of (seconds, metric) points and a PNG scatter plot
// of them (`iif plot`, used on `iif sweep` results for docs/benchmarks.md).
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/image.h"

namespace iif {

struct PlotPoint {
  std::string label;
  double x = 0, y = 0;
  bool highlight = false;  // drawn as a ring (the default configuration)
};

// Indices of the points on the front: no other point has x <= and y better-or-equal with one of
// them strictly better. x is always minimised (time); y is maximised or minimised. Sorted by x.
std::vector<size_t> pareto_front(const std::vector<PlotPoint>& points, bool maximize_y);

// Whether a metric name reads as "higher is better" (psnr, ssim, iou) or not (l2, mse, error).
bool higher_is_better(const std::string& metric);

// Rows of an `iif sweep` results.json (an array, or an object with "rows" / "variants"), each a
// point when it has both values. A key is looked up as a number in the row, then in its
// "metrics" object, then as the unique metric whose name ends in "." + key. The row named
// `default_label` (or without overrides) is highlighted.
std::vector<PlotPoint> points_from_results(const nlohmann::json& results, const std::string& x_key,
                                           const std::string& y_key, const std::string& default_label = "default");

struct PlotOptions {
  int width = 900, height = 600;
  std::string x_label = "seconds", y_label = "metric", title;
  bool log_x = true;
  bool maximize_y = true;
};

// RGB image: axes with ticks, grey points, the front as a red staircase with red points, the
// highlighted point as a blue ring, labels when a system font is available (OIIO render_text).
Image plot_pareto(const std::vector<PlotPoint>& points, const PlotOptions& options);

}  // namespace iif
