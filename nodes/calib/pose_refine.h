// Camera poses refined against the mesh by multi-view photometric consistency (the idea of
// Zhou & Koltun 2014, "Color map optimization for 3D reconstruction with consumer depth
// cameras"): points sampled on the mesh should look the same in every view that sees them, so
// each view's pose is moved until the colours it sees at those points agree with the other views.
// Every later stage assumes a pixel sees the mesh point its pose projects to; poses from
// structure from motion are off by pixels (docs/results.md, "Poses from COLMAP"), which costs
// several dB of fused albedo. docs/file-formats.md, "Refining the poses against the mesh".
//
// Per pyramid level (images blurred by a Gaussian, coarsest first, so that errors of a few pixels
// lie inside the basin) and per outer iteration:
//   1. visibility with the current poses: a depth map per view (one ray per pixel); a point is
//      seen when its tangent plane explains the depth map at its pixel and at rings of pixels
//      around it (so points near depth edges or creases, whose colour depends on sub-pixel pose,
//      are left out), it lies inside the image and is not seen too grazingly;
//   2. per-view gains (exposure, white balance of the grey level), fixed while the poses move;
//   3. Levenberg-Marquardt on all poses at once (a 6-DoF se(3) update per view; optionally a
//      focal-length scale shared by all views) on sum over points p and their views v of
//      huber(g_v I_v(project(T_v p)) - mean_u g_u I_u(project(T_u p))), visibility fixed. The
//      point's mean is eliminated, not alternated: alternating the mean and the poses (one view
//      at a time against the others' mean) converges very slowly along motions that many views
//      share, and those are the ones the images determine worst.
// On the blurred levels the views' common motion is taken out after each outer iteration (a blur
// covers different surface areas in different views, which biases it); the finest level may move
// it. Intrinsics stay fixed unless refine_focal. With a mesh in the frame there is no gauge
// freedom: every view moves. The result does not depend on the number of threads.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace iif::calib {

struct PoseRefineOptions {
  int points = 40000;           // surface points, area-uniform on the mesh
  int levels = 4;               // pyramid levels; blur sigma halves from coarsest_blur per level
  float coarsest_blur = 4.0f;   // Gaussian sigma (px) of the coarsest level
  int outer_iterations = 2;     // visibility and gains recomputed this often per level
  int inner_iterations = 10;    // joint Levenberg-Marquardt steps per outer iteration
  float min_cos = 0.25f;        // cosine between the view ray and the surface normal, at least
  float depth_tolerance = 0.01f;  // relative depth agreement of the visibility test
  float huber_k = 1.345f;       // Huber threshold in robust standard deviations of the residual
  bool exclude_edges = true;    // leave out points near depth edges and creases of a view
  // Also refine one focal-length scale shared by all views (fx, fy of every view times the
  // same factor; principal points stay). Off by default: intrinsics are the loader's.
  bool refine_focal = false;
  // Also refine a radial distortion k shared by all views that the given images still have (a
  // point at pinhole normalised coordinates (x, y) shows at (x, y)(1 + k r^2)): structure from
  // motion fits one that trades against the focal length (COLMAP's SIMPLE_RADIAL k = 0.027 on
  // distortion-free images, docs/results.md), and the loader undistorted the images by it.
  // With k != 0, scene_with_cameras resamples every image, truth map and id map by it.
  bool refine_radial = false;
  bool gains = true;            // estimate a per-view grey-level gain (else exposure only)
  // HDR input: grey levels are luminance^(1 / hdr_gamma) (1: linear). LDR values are used as
  // stored, already compressed by the camera. On the COLMAP pose study's path-traced HDR views
  // the exact poses drifted 0.24 deg (poses only) with linear grey levels, 0.16 deg with 2.2.
  float hdr_gamma = 2.2f;
  int min_points = 200;         // a view with fewer usable points keeps its pose
  float max_rotation_deg = 5;   // a view whose update goes beyond these keeps its pose
  float max_translation = 0.25f;  // (scene units)
  uint64_t seed = 1;
};

struct ViewPoseReport {
  std::string name;
  float rotation_deg = 0;     // angle of R_new R_old^T
  float translation = 0;      // distance between the old and the new camera centre
  float residual_before = 0;  // RMS of (gained grey level - the point's mean over its views), finest level, given poses
  float residual_after = 0;   // same, refined poses
  int points_before = 0, points_after = 0;  // points used in those residuals
  bool kept = false;          // an implausibly large update (max_rotation_deg, max_translation): pose unchanged
  float rejected_rotation_deg = 0, rejected_translation = 0;  // that update, when kept
};

struct PoseRefineResult {
  std::vector<Camera> cameras;  // per view, the refined camera (intrinsics unchanged unless refine_focal)
  std::vector<ViewPoseReport> views;
  int surface_points = 0;
  double focal_scale = 1;  // refined / given focal length (1 unless refine_focal)
  double radial_k = 0;     // residual radial distortion of the given images (0 unless refine_radial)
  double seconds = 0;
};

// Throws std::invalid_argument on a scene without triangles, views or images.
PoseRefineResult refine_poses(const Scene& scene, const PoseRefineOptions& options = {});

// A copy of `scene` (mesh, views, images, truth) whose views have `cameras` (one per view). With
// radial_k != 0 (PoseRefineResult::radial_k) each view is resampled by remove_radial_distortion.
std::shared_ptr<Scene> scene_with_cameras(const Scene& scene, const std::vector<Camera>& cameras, double radial_k = 0);

// Resamples the view's image, truth maps (bilinear) and object ids (nearest) into its pinhole
// camera, taking out a residual radial distortion k (the loader's undistortion,
// scene/colmap_camera.h).
void remove_radial_distortion(View& view, double radial_k);

// Angle in degrees between the rotations of two camera-to-world poses.
float rotation_difference_deg(const Mat4& a, const Mat4& b);

}  // namespace iif::calib
