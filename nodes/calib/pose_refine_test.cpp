// The pose refinement on a textured room: perturbed poses come back, exact poses stay put, and
// the result does not depend on the number of threads.
#include "calib/pose_refine.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "calib/textured_room_testing.h"

namespace iif::calib {
namespace {

struct PoseErrors {
  std::vector<float> rotation_deg, translation;
};

PoseErrors errors(const std::vector<Camera>& est, const Scene& truth) {
  PoseErrors e;
  for (size_t v = 0; v < est.size(); ++v) {
    e.rotation_deg.push_back(rotation_difference_deg(est[v].c2w, truth.views[v].camera.c2w));
    e.translation.push_back(length(est[v].c2w.translation() - truth.views[v].camera.c2w.translation()));
  }
  return e;
}

float median(std::vector<float> a) {
  std::sort(a.begin(), a.end());
  return a[a.size() / 2];
}

const Scene& room() {
  static const auto s = testing::textured_room();
  return *s;
}

std::vector<Camera> cameras_of(const Scene& s) {
  std::vector<Camera> c;
  for (const View& v : s.views) c.push_back(v.camera);
  return c;
}

std::shared_ptr<Scene> perturbed(float degrees, float distance, uint64_t seed) {
  std::vector<Camera> c = cameras_of(room());
  Pcg32 rng(seed, 7);
  for (Camera& cam : c) cam.c2w = testing::perturb(cam.c2w, degrees, distance, rng);
  return scene_with_cameras(room(), c);
}

TEST(PoseRefine, PerturbedPosesComeBack) {
  const auto start = perturbed(0.5f, 0.015f, 3);
  const PoseRefineResult r = refine_poses(*start);
  const PoseErrors before = errors(cameras_of(*start), room());
  const PoseErrors after = errors(r.cameras, room());
  int good = 0;
  for (size_t v = 0; v < after.rotation_deg.size(); ++v) {
    std::printf("view %zu: rotation %.3f -> %.3f deg, translation %.2f -> %.2f cm, residual %.4f -> %.4f, points %d -> %d%s\n",
                v, before.rotation_deg[v], after.rotation_deg[v], 100 * before.translation[v], 100 * after.translation[v],
                r.views[v].residual_before, r.views[v].residual_after, r.views[v].points_before, r.views[v].points_after,
                r.views[v].kept ? " (kept)" : "");
    if (after.rotation_deg[v] < 0.1f && after.translation[v] < 0.003f) ++good;
    EXPECT_LT(r.views[v].residual_after, r.views[v].residual_before) << "view " << v;
  }
  std::printf("median rotation %.3f -> %.3f deg, translation %.2f -> %.2f cm, %.2f s\n", median(before.rotation_deg),
              median(after.rotation_deg), 100 * median(before.translation), 100 * median(after.translation), r.seconds);
  EXPECT_GE(good, int(after.rotation_deg.size()) * 3 / 4);
  EXPECT_LT(median(after.rotation_deg), 0.05f);
  EXPECT_LT(median(after.translation), 0.002f);
}

// Exact poses move by at most `max_deg` per view and `mean_deg` on average.
void expect_stays_put(const PoseRefineOptions& o, float mean_deg, const char* what) {
  const PoseRefineResult r = refine_poses(room(), o);
  const PoseErrors e = errors(r.cameras, room());
  float mean = 0;
  for (size_t v = 0; v < e.rotation_deg.size(); ++v) {
    std::printf("%s, view %zu: moved %.4f deg, %.3f cm\n", what, v, e.rotation_deg[v], 100 * e.translation[v]);
    mean += e.rotation_deg[v] / float(e.rotation_deg.size());
    EXPECT_LT(e.rotation_deg[v], 0.04f) << what << ", view " << v;
    EXPECT_LT(e.translation[v], 0.003f) << what << ", view " << v;
  }
  EXPECT_LT(mean, mean_deg) << what;
}

TEST(PoseRefine, ExactPosesStayPut) {
  // Linear grey levels (hdr_gamma 1, version 1's only mode): measured mean 0.015 deg.
  PoseRefineOptions linear;
  linear.hdr_gamma = 1;
  expect_stays_put(linear, 0.02f, "linear grey levels");
  // The default compresses these noise-free test renders (HDR, values in [0, 1]) by 1/2.2, which
  // flattens the bright half of their texture: measured mean 0.0205 deg. On the path-traced HDR
  // views of the COLMAP pose study the same compression halves the drift from exact poses and
  // takes refined fused albedo from 26.79 to 28.11 dB (docs/results.md), hence the default.
  expect_stays_put(PoseRefineOptions{}, 0.025f, "hdr_gamma 2.2");
}

TEST(PoseRefine, SameResultForAnyThreadCount) {
  const auto start = perturbed(0.5f, 0.015f, 5);
  PoseRefineOptions o;
  o.levels = 1;
  o.outer_iterations = 1;
  std::vector<Camera> one, many;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = refine_poses(*start, o).cameras;
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 4);
    many = refine_poses(*start, o).cameras;
  }
  for (size_t v = 0; v < one.size(); ++v) EXPECT_EQ(one[v].c2w.m, many[v].c2w.m) << "view " << v;
}

TEST(PoseRefine, RefinesASharedFocalLength) {
  // The given focal length 3 % long (as COLMAP's often is) on top of perturbed poses.
  auto start = perturbed(0.5f, 0.015f, 9);
  for (View& v : start->views) {
    v.camera.fx *= 1.03f;
    v.camera.fy *= 1.03f;
  }
  PoseRefineOptions o;
  o.refine_focal = true;
  const PoseRefineResult r = refine_poses(*start, o);
  const PoseErrors e = errors(r.cameras, room());
  std::printf("focal scale %.5f (truth %.5f), median rotation %.3f deg, translation %.2f cm\n", r.focal_scale, 1 / 1.03,
              median(e.rotation_deg), 100 * median(e.translation));
  EXPECT_NEAR(r.focal_scale, 1 / 1.03, 0.002);
  EXPECT_NEAR(r.cameras[0].fx, room().views[0].camera.fx, 0.002 * room().views[0].camera.fx);
  EXPECT_LT(median(e.rotation_deg), 0.1f);
  EXPECT_LT(median(e.translation), 0.005f);
}

// The room seen through a lens with radial distortion k = 0.03 (about 3 px at the corners of
// these 160 x 120 views), as the loader leaves images that SfM undistorted by a wrong k.
constexpr float kTrueRadial = 0.03f;
const Scene& distorted_room() {
  static const auto s = testing::textured_room(12, 160, 120, 3, kTrueRadial);
  return *s;
}

TEST(PoseRefine, RefinesAResidualRadialDistortion) {
  std::vector<Camera> c = cameras_of(room());
  Pcg32 rng(11, 7);
  for (Camera& cam : c) {
    cam.c2w = testing::perturb(cam.c2w, 0.5f, 0.015f, rng);
    cam.fx *= 1.02f, cam.fy *= 1.02f;  // the focal length trades against k: both at once
  }
  const auto start = scene_with_cameras(distorted_room(), c);
  PoseRefineOptions o;
  o.refine_focal = o.refine_radial = true;
  const PoseRefineResult r = refine_poses(*start, o);
  const PoseErrors e = errors(r.cameras, room());
  std::printf("radial k %.5f (truth %.5f), focal scale %.5f (truth %.5f), median rotation %.3f deg, translation %.2f cm\n",
              r.radial_k, kTrueRadial, r.focal_scale, 1 / 1.02, median(e.rotation_deg), 100 * median(e.translation));
  EXPECT_NEAR(r.radial_k, kTrueRadial, 0.003);
  EXPECT_NEAR(r.focal_scale, 1 / 1.02, 0.002);
  EXPECT_LT(median(e.rotation_deg), 0.1f);
  EXPECT_LT(median(e.translation), 0.005f);

  // Without the radial term the same start ends further off (the distortion pulls the poses).
  o.refine_radial = false;
  const PoseErrors pinhole = errors(refine_poses(*start, o).cameras, room());
  std::printf("without refine_radial: median rotation %.3f deg, translation %.2f cm\n", median(pinhole.rotation_deg),
              100 * median(pinhole.translation));
  EXPECT_LT(median(e.rotation_deg), median(pinhole.rotation_deg));
}

TEST(PoseRefine, FindsNoRadialDistortionWhereThereIsNone) {
  PoseRefineOptions o;
  o.refine_radial = true;
  const PoseRefineResult r = refine_poses(room(), o);
  std::printf("radial k %.5f on distortion-free images\n", r.radial_k);
  EXPECT_LT(std::abs(r.radial_k), 0.002);
}

TEST(PoseRefine, RemovingTheDistortionGivesThePinholeImage) {
  // Resampled by the true k, the distorted view comes closest to the pinhole render (bilinear
  // resampling of the texture leaves an error of its own, so "closest" is against k off by half).
  const View& pinhole = room().views[3];
  auto mean_abs = [&](const Image& a) {
    double s = 0;
    int n = 0;
    for (int y = 8; y < a.height - 8; ++y)  // the border samples outside the distorted image
      for (int x = 8; x < a.width - 8; ++x)
        for (int ch = 0; ch < 3; ++ch, ++n) s += std::abs(a.at(x, y, ch) - pinhole.image.at(x, y, ch));
    return s / n;
  };
  auto resampled_error = [&](double k) {
    View v = distorted_room().views[3];
    remove_radial_distortion(v, k);
    return mean_abs(v.image);
  };
  const double before = mean_abs(distorted_room().views[3].image), at_truth = resampled_error(kTrueRadial),
               low = resampled_error(0.5 * kTrueRadial), high = resampled_error(1.5 * kTrueRadial);
  std::printf("mean |distorted - pinhole| %.4f; resampled by k/2 %.4f, k %.4f, 3k/2 %.4f\n", before, low, at_truth, high);
  EXPECT_LT(at_truth, 0.5 * before);
  EXPECT_LT(at_truth, low);
  EXPECT_LT(at_truth, high);

  // Ids are resampled by the nearest pixel: no id is blended into another.
  View v = distorted_room().views[3];
  v.object_index.assign(size_t(v.camera.width) * v.camera.height, 7);
  remove_radial_distortion(v, kTrueRadial);
  EXPECT_EQ(v.object_index, std::vector<int32_t>(v.object_index.size(), 7));
}

TEST(PoseRefine, SameIntrinsicsAndImagesForAnyThreadCount) {
  // The shared focal scale and radial k, and the images resampled by k, as well as the poses.
  std::vector<Camera> c = cameras_of(room());
  Pcg32 rng(13, 7);
  for (Camera& cam : c) cam.c2w = testing::perturb(cam.c2w, 0.5f, 0.015f, rng);
  const auto start = scene_with_cameras(distorted_room(), c);
  PoseRefineOptions o;
  o.levels = 1;
  o.outer_iterations = 1;
  o.refine_focal = o.refine_radial = true;
  PoseRefineResult one, many;
  {
    tbb::global_control g(tbb::global_control::max_allowed_parallelism, 1);
    one = refine_poses(*start, o);
  }
  {
    tbb::global_control g(tbb::global_control::max_allowed_parallelism, 4);
    many = refine_poses(*start, o);
  }
  EXPECT_EQ(one.focal_scale, many.focal_scale);
  EXPECT_EQ(one.radial_k, many.radial_k);
  EXPECT_NE(one.radial_k, 0.0);
  for (size_t v = 0; v < one.cameras.size(); ++v) EXPECT_EQ(one.cameras[v].c2w.m, many.cameras[v].c2w.m) << "view " << v;
  const auto a = scene_with_cameras(*start, one.cameras, one.radial_k), b = scene_with_cameras(*start, many.cameras, many.radial_k);
  for (size_t v = 0; v < a->views.size(); ++v) EXPECT_EQ(a->views[v].image.data, b->views[v].image.data) << "view " << v;
}

TEST(PoseRefine, RejectsSceneWithoutImages) {
  auto s = scene_with_cameras(room(), cameras_of(room()));
  s->views[0].image = Image();
  EXPECT_THROW(refine_poses(*s), std::invalid_argument);
}

}  // namespace
}  // namespace iif::calib
