// Pose refinement against the mesh (calib/pose_refine.h) on a COLMAP folder whose poses are
// approximate, measured against the same scene with exact poses (views matched by name):
//   pose_refine_bench EXACT_FOLDER APPROX_FOLDER [name=value ...]
// e.g. the COLMAP pose study's OUT/exact and OUT/colmap_poses (bench/scene/colmap_pose_study.sh).
// Prints per view the rotation / camera-centre error before and after, then a JSON summary.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "calib/pose_refine.h"
#include "render/ray_scene.h"
#include "scene/colmap_loader.h"

using namespace iif;

namespace {
// Mean distance in pixels between where a mesh point appears in the exact camera (the pixel
// centres of every 4th pixel, ray cast) and where `est` projects it: the error that every
// later stage sees, intrinsics included.
float pixel_error(const RayScene& rs, const Camera& exact, const Camera& est) {
  double sum = 0;
  int n = 0;
  for (int y = 2; y < exact.height; y += 4)
    for (int x = 2; x < exact.width; x += 4) {
      const Hit h = rs.intersect(exact.ray(x + 0.5f, y + 0.5f));
      if (!h.valid) continue;
      Vec2f uv;
      if (!est.project(rs.hit_position(h), uv)) continue;
      sum += std::hypot(uv.x - (x + 0.5f), uv.y - (y + 0.5f));
      ++n;
    }
  return n ? float(sum / n) : 0.0f;
}

struct Stats {
  std::vector<float> v;
  void add(float x) { v.push_back(x); }
  float mean() const {
    float s = 0;
    for (float x : v) s += x;
    return v.empty() ? 0 : s / float(v.size());
  }
  float median() const {
    auto c = v;
    std::sort(c.begin(), c.end());
    return c.empty() ? 0 : c[c.size() / 2];
  }
  float max() const { return v.empty() ? 0 : *std::max_element(v.begin(), v.end()); }
};
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s EXACT_FOLDER APPROX_FOLDER [name=value ...]\n", argv[0]);
    return 2;
  }
  scene::LoadOptions lo;
  lo.load_truth = false;
  scene::LoadReport r1, r2;
  auto exact = scene::load_colmap(argv[1], lo, r1);
  auto approx = scene::load_colmap(argv[2], lo, r2);
  calib::PoseRefineOptions o;
  for (int i = 3; i < argc; ++i) {  // name=value
    const std::string arg = argv[i];
    const size_t eq = arg.find('=');
    const std::string key = arg.substr(0, eq);
    const double val = eq == std::string::npos ? 1.0 : std::atof(arg.c_str() + eq + 1);
    if (key == "points") o.points = int(val);
    else if (key == "levels") o.levels = int(val);
    else if (key == "coarsest_blur") o.coarsest_blur = float(val);
    else if (key == "outer_iterations") o.outer_iterations = int(val);
    else if (key == "inner_iterations") o.inner_iterations = int(val);
    else if (key == "min_cos") o.min_cos = float(val);
    else if (key == "depth_tolerance") o.depth_tolerance = float(val);
    else if (key == "huber_k") o.huber_k = float(val);
    else if (key == "exclude_edges") o.exclude_edges = val != 0;
    else if (key == "refine_focal") o.refine_focal = val != 0;
    else if (key == "gains") o.gains = val != 0;
    else {
      std::fprintf(stderr, "unknown option '%s'\n", arg.c_str());
      return 2;
    }
  }
  const calib::PoseRefineResult res = calib::refine_poses(*approx, o);
  std::map<std::string, const Camera*> truth;
  for (const View& v : exact->views) truth[v.name] = &v.camera;
  Stats rb, ra, tb, ta, pb, pa;
  const RayScene rs(exact->mesh);
  for (size_t v = 0; v < approx->views.size(); ++v) {
    auto it = truth.find(approx->views[v].name);
    if (it == truth.end()) continue;
    const Camera& t = *it->second;
    const float rot0 = calib::rotation_difference_deg(approx->views[v].camera.c2w, t.c2w);
    const float rot1 = calib::rotation_difference_deg(res.cameras[v].c2w, t.c2w);
    const float tr0 = length(approx->views[v].camera.c2w.translation() - t.c2w.translation());
    const float tr1 = length(res.cameras[v].c2w.translation() - t.c2w.translation());
    const float px0 = pixel_error(rs, t, approx->views[v].camera), px1 = pixel_error(rs, t, res.cameras[v]);
    rb.add(rot0), ra.add(rot1), tb.add(100 * tr0), ta.add(100 * tr1), pb.add(px0), pa.add(px1);
    std::printf("%s: rotation %.3f -> %.3f deg, centre %.2f -> %.2f cm, pixels %.2f -> %.2f, residual %.4f -> %.4f%s\n",
                approx->views[v].name.c_str(), rot0, rot1, 100 * tr0, 100 * tr1, px0, px1, res.views[v].residual_before,
                res.views[v].residual_after, res.views[v].kept ? " (kept)" : "");
  }
  std::printf(
      "{\"focal_scale\": %.5f, \"exact_over_given_focal\": %.5f, \"views\": %zu, \"seconds\": %.2f, \"rotation_deg\": {\"before\": {\"mean\": %.4f, \"median\": %.4f, \"max\": %.4f}, "
      "\"after\": {\"mean\": %.4f, \"median\": %.4f, \"max\": %.4f}}, \"translation_cm\": {\"before\": {\"mean\": %.3f, "
      "\"median\": %.3f, \"max\": %.3f}, \"after\": {\"mean\": %.3f, \"median\": %.3f, \"max\": %.3f}}, "
      "\"pixels\": {\"before\": {\"mean\": %.3f, \"median\": %.3f, \"max\": %.3f}, \"after\": {\"mean\": %.3f, \"median\": %.3f, \"max\": %.3f}}}\n",
      res.focal_scale, double(exact->views[0].camera.fx) / approx->views[0].camera.fx, rb.v.size(), res.seconds, rb.mean(), rb.median(), rb.max(), ra.mean(), ra.median(), ra.max(), tb.mean(), tb.median(),
      tb.max(), ta.mean(), ta.median(), ta.max(), pb.mean(), pb.median(), pb.max(), pa.mean(), pa.median(), pa.max());
  return 0;
}
