// ipt.surface_light_field — mean observed radiance on a sparse voxel grid (docs/method.md §6.1)
// -----------------------------------------------------------------------------------------
// Every pixel-centre hit of every view that is no exposure bracket contributes its linear radiance to the voxel of a
// resolution^3 grid over the scene cube (scalar min/max of the hit points, padded by 1%) that
// holds it; each occupied voxel keeps the mean. HDR pixels are radiance as is; LDR pixels are
// inverted through the camera response (the connected `camera_response`, else x^(1/gamma) with
// the `gamma` guess) and divided by the view's exposure; a saturated LDR channel is a lower bound
// and counts only where its voxel has no unclipped reading of that channel (then the largest
// bound is kept; surface_light_field.h says why). The grid stands in for indirect light
// in the lighting solve and the transport cache: a secondary ray that hits a non-emitter
// returns the SLF value there.
//
// Parameters
//   resolution  grid cells per axis (default 256)
//   gamma       initial camera-response guess for LDR input without a camera_response (2.2)
// Metrics: voxels (occupied), clipped_reading_fraction (of the pixel channels),
//   clipped_only_fraction (of the voxel channels: no unclipped reading, a lower bound), seconds.
// Version 2: saturated readings no longer enter the means (HDR output unchanged). Version 3: the
// views that are exposure brackets (ipt/brackets.h) are left out: they read the lights.
#include <chrono>

#include "iif/param_binding.h"
#include "iif/registry.h"
#include "ipt/node_common.h"
#include "ipt/surface_light_field.h"

namespace iif::ipt {
namespace {

// The node's parameters (besides the shared `pass`): the grid resolution and the response guess
// it reads LDR through without a camera_response input.
struct SurfaceLightFieldNodeOptions {
  int resolution = 256;
  double gamma = 2.2;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<SurfaceLightFieldNodeOptions>& surface_light_field_params() {
  using O = SurfaceLightFieldNodeOptions;
  static const auto params =
      ParamBinder<O>()
          .param_int("resolution", &O::resolution, 1, 1024, "grid cells per axis over the scene cube")
          .param_float("gamma", &O::gamma, 0.5, 5.0, "camera-response guess for LDR input without camera_response");
  return params;
}

NodeDef make_surface_light_field_node() {
  NodeSchema s("ipt.surface_light_field", 3, "sparse voxel grid of the mean observed linear radiance of the views");
  s.input("scene", "Scene", "mesh, views, images, exposures")
      .input("gbuffers", "GBuffers", "pixel-centre hits (render.gbuffer, spp 1)")
      .optional_input("camera_response", "CameraResponse", "LDR inverse response; default x^(1/gamma)")
      .output("slf", "SurfaceLightField");
  surface_light_field_params().declare(s);
  add_pass_param(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto t0 = std::chrono::steady_clock::now();
    auto scene = ctx.require<Scene>("scene");
    if (skip_camera_response_pass(ctx, *scene)) {
      ctx.output("slf", std::make_shared<SurfaceLightField>());
      return;
    }
    auto g = ctx.require<GBuffers>("gbuffers");
    check_gbuffers(*scene, *g, ctx);
    auto crf_in = ctx.input_as<CameraResponse>("camera_response");
    const SurfaceLightFieldNodeOptions o = surface_light_field_params().fill(ctx);
    MonotoneCrf crf = response_for(*scene, crf_in.get(), o.gamma);
    SlfBuildStats stats;
    auto slf = SurfaceLightField::build(*scene, *g, crf, o.resolution, &stats);
    if (slf->voxels() == 0) ctx.warn("no pixel hits the mesh: the surface light field is empty (indirect light 0)");
    ctx.metric("voxels", double(slf->voxels()));
    ctx.metric("clipped_reading_fraction", stats.readings ? double(stats.clipped_readings) / double(stats.readings) : 0.0);
    ctx.metric("clipped_only_fraction",
               stats.channels ? double(stats.clipped_only_channels) / double(stats.channels) : 0.0);
    ctx.metric("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ctx.output("slf", slf);
  };
  return def;
}

}  // namespace
IIF_REGISTER_TYPE(SurfaceLightField);
IIF_REGISTER_NODE(make_surface_light_field_node);
}  // namespace iif::ipt
