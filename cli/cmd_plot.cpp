// `iif plot`: run time against error from `iif sweep` results, as a PNG with the Pareto front.
#include <cstdio>
#include <fstream>

#include "command.h"
#include "core/image_io.h"
#include "export/pareto_plot.h"

namespace iif::cli {
namespace {

int plot_main(const std::vector<std::string>& argv) {
  auto p = parse_args(argv, {"--maximize", "--minimize", "--linear-x"},
                      {"--x", "--y", "--out", "--title", "--default"});
  if (p.positionals.size() != 1) throw UsageError("expected one results.json");
  std::string x = p.value("--x").value_or("seconds");
  auto y = p.value("--y");
  if (!y) throw UsageError("--y METRIC is required (e.g. --y albedo_psnr)");
  std::ifstream in(p.positionals[0]);
  if (!in) {
    std::fprintf(stderr, "iif plot: cannot read %s\n", p.positionals[0].c_str());
    return kExitUsage;
  }
  nlohmann::json results;
  try {
    results = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "iif plot: %s: %s\n", p.positionals[0].c_str(), e.what());
    return kExitUsage;
  }
  auto pts = points_from_results(results, x, *y, p.value("--default").value_or("default"));
  if (pts.empty()) {
    std::fprintf(stderr, "iif plot: no row of %s has both '%s' and '%s'\n", p.positionals[0].c_str(), x.c_str(),
                 y->c_str());
    return kExitFailed;
  }
  PlotOptions o;
  o.x_label = x;
  o.y_label = *y;
  o.title = p.value("--title").value_or("");
  o.log_x = !p.has("--linear-x");
  o.maximize_y = p.has("--maximize") ? true : (p.has("--minimize") ? false : higher_is_better(*y));
  std::string out = p.value("--out").value_or("runtime_vs_error.png");
  write_image(out, plot_pareto(pts, o));
  auto front = pareto_front(pts, o.maximize_y);
  std::printf("%zu points, %zu on the Pareto front (%s %s):\n", pts.size(), front.size(), *y == "" ? "" : y->c_str(),
              o.maximize_y ? "higher is better" : "lower is better");
  for (size_t i : front) std::printf("  %-40s %10.3f s  %10.4f\n", pts[i].label.c_str(), pts[i].x, pts[i].y);
  for (const auto& pt : pts)
    if (pt.highlight) {
      bool on = false;
      for (size_t i : front) on |= &pts[i] == &pt;
      std::printf("default '%s': %s the front\n", pt.label.c_str(), on ? "on" : "off");
    }
  std::printf("wrote %s\n", out.c_str());
  return kExitOk;
}

}  // namespace
}  // namespace iif::cli

IIF_CLI_COMMAND("plot", "run time against error of sweep results, with the Pareto front (PNG)",
                "usage: iif plot RESULTS.json --y METRIC [--x seconds] [--out plot.png] [--title T]\n"
                "                [--default NAME] [--maximize|--minimize] [--linear-x]\n"
                "  One point per row of `iif sweep`'s results.json; keys are looked up in the row, its\n"
                "  metrics, or as the unique metric ending in .KEY. The Pareto front (x minimised, y\n"
                "  maximised for psnr/ssim/iou, else minimised) is drawn in red; the row named\n"
                "  NAME (default 'default', or the row without overrides) gets a blue ring.\n",
                iif::cli::plot_main);
