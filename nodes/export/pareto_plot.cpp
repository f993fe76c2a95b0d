#include "export/pareto_plot.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace iif {

std::vector<size_t> pareto_front(const std::vector<PlotPoint>& pts, bool maximize_y) {
  std::vector<size_t> order(pts.size());
  std::iota(order.begin(), order.end(), size_t(0));
  auto better = [&](double a, double b) { return maximize_y ? a > b : a < b; };
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (pts[a].x != pts[b].x) return pts[a].x < pts[b].x;
    return better(pts[a].y, pts[b].y);
  });
  std::vector<size_t> front;
  for (size_t i : order) {
    if (!std::isfinite(pts[i].x) || !std::isfinite(pts[i].y)) continue;
    if (front.empty() || better(pts[i].y, pts[front.back()].y)) front.push_back(i);
  }
  return front;
}

bool higher_is_better(const std::string& m) {
  for (const char* k : {"psnr", "ssim", "iou", "accuracy"})
    if (m.find(k) != std::string::npos) return true;
  return false;
}

namespace {
bool lookup(const nlohmann::json& row, const std::string& key, double& out) {
  if (row.contains(key) && row[key].is_number()) return out = row[key].get<double>(), true;
  for (const char* group : {"metrics", "times", "seconds_per_node"}) {
    if (!row.contains(group) || !row[group].is_object()) continue;
    const auto& m = row[group];
    if (m.contains(key) && m[key].is_number()) return out = m[key].get<double>(), true;
    int found = 0;
    for (auto it = m.begin(); it != m.end(); ++it) {
      const std::string& k = it.key();
      if (k.size() > key.size() && k.compare(k.size() - key.size(), key.size(), key) == 0 &&
          k[k.size() - key.size() - 1] == '.' && it.value().is_number()) {
        out = it.value().get<double>();
        ++found;
      }
    }
    if (found == 1) return true;
  }
  return false;
}
}  // namespace

std::vector<PlotPoint> points_from_results(const nlohmann::json& results, const std::string& xk, const std::string& yk,
                                           const std::string& default_label) {
  const nlohmann::json* rows = &results;
  for (const char* k : {"rows", "variants", "results"})
    if (results.is_object() && results.contains(k)) rows = &results[k];
  std::vector<PlotPoint> pts;
  if (!rows->is_array()) return pts;
  for (size_t i = 0; i < rows->size(); ++i) {
    const auto& r = (*rows)[i];
    PlotPoint p;
    if (!lookup(r, xk, p.x) || !lookup(r, yk, p.y)) continue;
    for (const char* k : {"name", "variant", "label", "id"})
      if (r.contains(k) && r[k].is_string()) {
        p.label = r[k];
        break;
      }
    if (p.label.empty()) p.label = std::string("#").append(std::to_string(i));  // (operator+ trips a GCC 12 -Wrestrict false positive)
    bool no_overrides = r.contains("overrides") && r["overrides"].empty();
    p.highlight = p.label == default_label || no_overrides;
    pts.push_back(p);
  }
  return pts;
}

namespace {
struct Canvas {
  Image img;
  void px(int x, int y, Vec3f c) {
    if (x >= 0 && y >= 0 && x < img.width && y < img.height) set_rgb(img, x, y, c);
  }
  void line(int x0, int y0, int x1, int y1, Vec3f c, int thick = 1) {
    int n = std::max(std::abs(x1 - x0), std::abs(y1 - y0)) + 1;
    for (int i = 0; i < n; ++i) {
      int x = x0 + int(std::lround(double(x1 - x0) * i / std::max(n - 1, 1)));
      int y = y0 + int(std::lround(double(y1 - y0) * i / std::max(n - 1, 1)));
      for (int dy = -(thick / 2); dy <= thick / 2; ++dy)
        for (int dx = -(thick / 2); dx <= thick / 2; ++dx) px(x + dx, y + dy, c);
    }
  }
  void disc(int cx, int cy, float r, Vec3f c, float inner = -1) {
    for (int y = int(cy - r - 1); y <= int(cy + r + 1); ++y)
      for (int x = int(cx - r - 1); x <= int(cx + r + 1); ++x) {
        float d = std::hypot(float(x - cx), float(y - cy));
        if (d <= r && d >= inner) px(x, y, c);
      }
  }
};

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}
}  // namespace

Image plot_pareto(const std::vector<PlotPoint>& pts, const PlotOptions& o) {
  Canvas cv{Image(o.width, o.height, 3, 1.0f)};
  const int L = 90, R = 30, T = 50, B = 70;
  const int pw = o.width - L - R, ph = o.height - T - B;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const auto& p : pts) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || (o.log_x && p.x <= 0)) continue;
    double x = o.log_x ? std::log10(p.x) : p.x;
    xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, p.y), ymax = std::max(ymax, p.y);
  }
  if (xmin > xmax) xmin = 0, xmax = 1, ymin = 0, ymax = 1;
  double xpad = std::max(0.05 * (xmax - xmin), 0.05), ypad = std::max(0.08 * (ymax - ymin), 1e-6);
  xmin -= xpad, xmax += xpad, ymin -= ypad, ymax += ypad;
  auto X = [&](double x) { return L + int(std::lround(((o.log_x ? std::log10(std::max(x, 1e-300)) : x) - xmin) / (xmax - xmin) * pw)); };
  auto Y = [&](double y) { return T + ph - int(std::lround((y - ymin) / (ymax - ymin) * ph)); };
  const Vec3f black(0.0f), grid(0.88f), grey(0.55f), red(0.85f, 0.1f, 0.1f), blue(0.1f, 0.3f, 0.9f);

  // Grid and ticks: decades (and 2, 5 subdivisions) on a log x axis, ~6 steps on y.
  std::vector<std::pair<int, std::string>> xt, yt;
  if (o.log_x) {
    for (int e = int(std::floor(xmin)); e <= int(std::ceil(xmax)); ++e)
      for (double m : {1.0, 2.0, 5.0}) {
        double v = m * std::pow(10.0, e), lv = std::log10(v);
        if (lv >= xmin && lv <= xmax) xt.push_back({X(v), fmt(v)});
      }
  } else {
    double step = std::pow(10.0, std::floor(std::log10((xmax - xmin) / 5)));
    for (double v = std::ceil(xmin / step) * step; v <= xmax; v += step) xt.push_back({X(v), fmt(v)});
  }
  double ystep = std::pow(10.0, std::floor(std::log10((ymax - ymin) / 5)));
  while ((ymax - ymin) / ystep > 8) ystep *= 2;
  for (double v = std::ceil(ymin / ystep) * ystep; v <= ymax; v += ystep) yt.push_back({Y(v), fmt(v)});
  for (auto& [x, s] : xt) cv.line(x, T, x, T + ph, grid);
  for (auto& [y, s] : yt) cv.line(L, y, L + pw, y, grid);
  cv.line(L, T + ph, L + pw, T + ph, black, 2);
  cv.line(L, T, L, T + ph, black, 2);
  for (auto& [x, s] : xt) cv.line(x, T + ph, x, T + ph + 6, black);
  for (auto& [y, s] : yt) cv.line(L - 6, y, L, y, black);

  std::vector<size_t> front = pareto_front(pts, o.maximize_y);
  // Staircase through the front: from each point right to the next x, then to its y.
  for (size_t i = 0; i + 1 < front.size(); ++i) {
    const auto &a = pts[front[i]], &b = pts[front[i + 1]];
    cv.line(X(a.x), Y(a.y), X(b.x), Y(a.y), red, 2);
    cv.line(X(b.x), Y(a.y), X(b.x), Y(b.y), red, 2);
  }
  std::vector<bool> on_front(pts.size(), false);
  for (size_t i : front) on_front[i] = true;
  for (size_t i = 0; i < pts.size(); ++i)
    if (!on_front[i] && std::isfinite(pts[i].y)) cv.disc(X(pts[i].x), Y(pts[i].y), 5, grey);
  for (size_t i : front) cv.disc(X(pts[i].x), Y(pts[i].y), 6, red);
  for (const auto& p : pts)
    if (p.highlight) cv.disc(X(p.x), Y(p.y), 11, blue, 8);

  // Text through OIIO when a font is installed; the plot stays readable without it (ticks).
  OIIO::ImageBuf buf(OIIO::ImageSpec(o.width, o.height, 3, OIIO::TypeDesc::FLOAT), cv.img.data.data());
  auto text = [&](int x, int y, const std::string& s, int size, Vec3f c, OIIO::ImageBufAlgo::TextAlignX ax = OIIO::ImageBufAlgo::TextAlignX::Left) {
    float col[3] = {c.x, c.y, c.z};
    OIIO::ImageBufAlgo::render_text(buf, x, y, s, size, "DejaVuSans", col, ax, OIIO::ImageBufAlgo::TextAlignY::Baseline);
  };
  for (auto& [x, s] : xt) text(x, T + ph + 22, s, 14, black, OIIO::ImageBufAlgo::TextAlignX::Center);
  for (auto& [y, s] : yt) text(L - 10, y + 5, s, 14, black, OIIO::ImageBufAlgo::TextAlignX::Right);
  text(L + pw / 2, o.height - 18, o.x_label + (o.log_x ? " (log scale)" : ""), 16, black, OIIO::ImageBufAlgo::TextAlignX::Center);
  text(12, T - 14, o.y_label + (o.maximize_y ? " (higher is better)" : " (lower is better)"), 16, black);
  if (!o.title.empty()) text(L + pw / 2, 24, o.title, 18, black, OIIO::ImageBufAlgo::TextAlignX::Center);
  // Point labels: the default's and the front's first, each at the first of four spots around
  // its point (right-above, right-below, left-above, left-below) whose box (estimated from the
  // character count) overlaps no label placed before, so that close points stay readable.
  std::vector<size_t> order;
  for (size_t i = 0; i < pts.size(); ++i)
    if (pts[i].highlight || on_front[i]) order.push_back(i);
  for (size_t i = 0; i < pts.size(); ++i)
    if (!pts[i].highlight && !on_front[i]) order.push_back(i);
  struct Box {
    int x0, y0, x1, y1;
  };
  std::vector<Box> placed;
  for (size_t i : order) {
    if (!std::isfinite(pts[i].y)) continue;
    int w = int(7 * pts[i].label.size()), px = X(pts[i].x), py = Y(pts[i].y);
    const int spots[4][2] = {{px + 10, py - 8}, {px + 10, py + 18}, {px - 10 - w, py - 8}, {px - 10 - w, py + 18}};
    int best = 0;
    for (int k = 0; k < 4; ++k) {
      Box b{spots[k][0], spots[k][1] - 12, spots[k][0] + w, spots[k][1] + 3};
      bool free = b.x0 >= 0 && b.x1 <= o.width;
      for (const Box& q : placed) free = free && (b.x1 < q.x0 || q.x1 < b.x0 || b.y1 < q.y0 || q.y1 < b.y0);
      if (free) {
        best = k;
        break;
      }
    }
    placed.push_back({spots[best][0], spots[best][1] - 12, spots[best][0] + w, spots[best][1] + 3});
    text(spots[best][0], spots[best][1], pts[i].label, 12, pts[i].highlight ? blue : (on_front[i] ? red : grey));
  }
  text(L + pw - 250, T + ph - 12, "red: Pareto front   blue ring: default", 13, black);
  Image out(o.width, o.height, 3);
  buf.get_pixels(OIIO::ROI(0, o.width, 0, o.height, 0, 1, 0, 3), OIIO::TypeDesc::FLOAT, out.data.data());
  return out;
}

}  // namespace iif
