// calib.refine_poses — camera poses refined against the mesh by photometric consistency
// -----------------------------------------------------------------------------------------
// Scene -> Scene with every view's pose (View::camera.c2w) refined so that the grey levels the
// views see at points sampled on the mesh agree (calib/pose_refine.h); images, exposures and
// truth pass through, intrinsics too unless refine_focal, pixels too unless refine_radial finds a
// residual distortion (then every image, truth map and id map is resampled by it). G-buffers and everything else downstream are derived from
// the cameras, so they follow. A loaded per-view segmentation (View::object_index) passes
// through too: it is an observation on the photo's pixel grid like the image, which the refined
// pose matches better. Meant after a loader whose poses come from structure from motion; not in
// graphs/iif.json. docs/file-formats.md, "Refining the poses against the mesh".
//
// Parameters: docs/nodes.md (`iif nodes calib.refine_poses`); defaults are PoseRefineOptions'.
//   levels = 0 passes the scene through unchanged. Version 2: HDR grey levels compressed by
//   hdr_gamma (2.2; version 1 used linear luminance, hdr_gamma = 1).
// Metrics: mean/max_rotation_deg and mean/max_translation (the change per view),
//   residual_before/after (mean over views of the RMS grey-level residual at the finest level),
//   kept_views (updates rejected as implausible), surface_points, focal_scale (refined / given
//   focal length; 1 unless refine_focal), radial_k (the residual distortion taken out; 0 unless
//   refine_radial), seconds.
#include <algorithm>
#include <string>

#include "calib/pose_refine.h"
#include "iif/param_binding.h"
#include "iif/registry.h"

namespace iif::calib {
namespace {

const ParamBinder<PoseRefineOptions>& refine_poses_params() {
  using O = PoseRefineOptions;
  static const auto params =
      ParamBinder<O>()
          .param_int("points", &O::points, 100, 1 << 22, "surface points sampled on the mesh (area-uniform)")
          .param_int("levels", &O::levels, 0, 8, "pyramid levels, coarsest first; 0 = pass the scene through")
          .param_float("coarsest_blur", &O::coarsest_blur, 0.3, 64,
                       "Gaussian sigma in pixels of the coarsest level (halved per level); about the pose error in pixels")
          .param_int("outer_iterations", &O::outer_iterations, 1, 32, "visibility and gains recomputed this often per level")
          .param_int("inner_iterations", &O::inner_iterations, 1, 100, "joint Levenberg-Marquardt steps on all poses per outer iteration")
          .param_float("min_cos", &O::min_cos, 0, 1, "cosine between view ray and surface normal, at least")
          .param_float("depth_tolerance", &O::depth_tolerance, 1e-5, 1, "relative depth agreement of the visibility test")
          .param_float("huber_k", &O::huber_k, 0.1, 100, "Huber threshold in robust standard deviations of the residual")
          .param_bool("exclude_edges", &O::exclude_edges, "leave out points near a view's depth edges and creases")
          .param_bool("refine_focal", &O::refine_focal,
                      "also refine one focal-length scale shared by all views (structure from motion's focal length is often a few % off)")
          .param_bool("refine_radial", &O::refine_radial,
                      "also refine one radial distortion k shared by all views that the images still have, and resample them by it "
                      "(structure from motion's k trades against its focal length)")
          .param_bool("gains", &O::gains, "estimate a per-view grey-level gain (else HDR images are divided by the exposure)")
          .param_float("hdr_gamma", &O::hdr_gamma, 1, 5,
                       "HDR input: grey level = luminance^(1/hdr_gamma), so that emitters and highlights do not dominate (1: linear)")
          .param_int("min_points", &O::min_points, 6, 1 << 22, "a view with fewer usable points keeps its pose in that outer iteration")
          .param_float("max_rotation_deg", &O::max_rotation_deg, 0, 180, "a view that turns further keeps its pose")
          .param_float("max_translation", &O::max_translation, 0, 1e6, "a view that moves further (scene units) keeps its pose");
  return params;
}

NodeDef make_refine_poses_node() {
  NodeSchema s("calib.refine_poses", 2, "camera poses refined against the mesh by multi-view photometric consistency");
  s.input("scene", "Scene", "mesh, views with images and approximate poses").output("scene", "Scene");
  refine_poses_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    PoseRefineOptions o = refine_poses_params().fill(ctx);
    if (o.levels == 0) {
      ctx.info("levels = 0: the poses pass through unrefined");
      ctx.output("scene", scene);
      return;
    }
    o.seed = ctx.seed();
    ctx.progress(0.05, "refining " + std::to_string(scene->views.size()) + " poses");
    const PoseRefineResult r = refine_poses(*scene, o);
    auto out = scene_with_cameras(*scene, r.cameras, r.radial_k);
    double rot_sum = 0, rot_max = 0, tr_sum = 0, tr_max = 0, before = 0, after = 0;
    int kept = 0;
    for (size_t v = 0; v < r.views.size(); ++v) {
      const ViewPoseReport& p = r.views[v];
      rot_sum += p.rotation_deg;
      rot_max = std::max(rot_max, double(p.rotation_deg));
      tr_sum += p.translation;
      tr_max = std::max(tr_max, double(p.translation));
      before += p.residual_before;
      after += p.residual_after;
      kept += p.kept;
      if (p.kept)
        ctx.warn("view '" + p.name + "': the refined pose turned " + std::to_string(p.rejected_rotation_deg) + " deg and moved " +
                 std::to_string(p.rejected_translation) + " (max_rotation_deg " + std::to_string(o.max_rotation_deg) +
                 ", max_translation " + std::to_string(o.max_translation) + "): implausible, kept the given pose");
    }
    const double n = double(std::max<size_t>(1, r.views.size()));
    ctx.metric("mean_rotation_deg", rot_sum / n);
    ctx.metric("max_rotation_deg", rot_max);
    ctx.metric("mean_translation", tr_sum / n);
    ctx.metric("max_translation", tr_max);
    ctx.metric("residual_before", before / n);
    ctx.metric("residual_after", after / n);
    ctx.metric("kept_views", kept);
    ctx.metric("surface_points", r.surface_points);
    ctx.metric("focal_scale", r.focal_scale);
    ctx.metric("radial_k", r.radial_k);
    ctx.metric("seconds", r.seconds);
    ctx.info("poses refined: rotation change mean " + std::to_string(rot_sum / n) + " deg, residual " +
             std::to_string(before / n) + " -> " + std::to_string(after / n));
    ctx.output("scene", std::shared_ptr<const Scene>(std::move(out)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_refine_poses_node);
}  // namespace iif::calib
