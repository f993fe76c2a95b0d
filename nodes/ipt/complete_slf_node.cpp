// ipt.complete_slf — the surface light field completed on surfaces no view saw
// -----------------------------------------------------------------------------------------
// Between ipt.lighting and ipt.transport_cache (graphs/parts/inverse_pass.json): voxels of the SLF
// that no view observed get the diffuse light their surface reflects under the solved emitters
// and the fused materials (one bounce: NEE + a cosine ray into the SLF; ipt/slf_completion.h), so
// that the cache, and the fit that reads it, sees the same light the lighting solve modelled
// there (ipt.lighting `model_unseen`). Observed voxels keep their values bit for bit.
// docs/method.md §6.6; docs/inverse-rendering.md, "Completing the surface light field".
//
// Parameters: docs/nodes.md (`iif nodes ipt.complete_slf`); defaults are SlfCompletionOptions'.
//   samples = 0 passes the SLF through unchanged (the ablation).
// Metrics: completed_voxels, completed_fraction (of the SLF's voxels after completion),
//   unseen_point_fraction (of the sample points on non-emitter triangles), outside_cube_fraction
//   (points outside the SLF's cube: not stored), rays, mean_completed_radiance, seconds.
#include <chrono>

#include "iif/param_binding.h"
#include "iif/registry.h"
#include "ipt/node_common.h"
#include "ipt/slf_completion.h"

namespace iif::ipt {
namespace {

struct CompleteSlfNodeOptions {
  int samples = SlfCompletionOptions{}.samples;
  double density = SlfCompletionOptions{}.density;
};

const ParamBinder<CompleteSlfNodeOptions>& complete_slf_params() {
  using O = CompleteSlfNodeOptions;
  static const auto params =
      ParamBinder<O>()
          .param_int("samples", &O::samples, 0, 1 << 16,
                     "estimates per completed voxel (each on both sides: one NEE sample + one cosine ray); 0 = pass the SLF through")
          .param_float("density", &O::density, 0.01, 64, "sample points per voxel-face area of each triangle");
  return params;
}

NodeDef make_complete_slf_node() {
  NodeSchema s("ipt.complete_slf", 1, "the surface light field completed on surfaces no view saw, under the solved emitters");
  s.input("scene", "Scene", "the mesh")
      .input("slf", "SurfaceLightField", "the observed surface light field")
      .input("emitters", "EmitterSet", "solved emission (ipt.lighting)")
      .input("materials", "MaterialField", "the fused base materials: the unseen surfaces' diffuse albedo")
      .output("slf", "SurfaceLightField");
  complete_slf_params().declare(s);
  add_pass_param(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto t0 = std::chrono::steady_clock::now();
    auto scene = ctx.require<Scene>("scene");
    auto slf = ctx.require<SurfaceLightField>("slf");
    if (skip_camera_response_pass(ctx, *scene)) {
      ctx.output("slf", slf);
      return;
    }
    const CompleteSlfNodeOptions p = complete_slf_params().fill(ctx);
    if (p.samples == 0) {
      ctx.info("samples = 0: the surface light field passes through uncompleted");
      ctx.output("slf", slf);
      return;
    }
    auto emitters = ctx.require<EmitterSet>("emitters");
    auto materials = ctx.require<MaterialField>("materials");
    SlfCompletionOptions o;
    o.samples = p.samples;
    o.density = float(p.density);
    o.seed = ctx.seed();
    ctx.progress(0.05, "completing the surface light field");
    SlfCompletion c = complete_slf(scene->mesh, *slf, *emitters, *materials, o);
    const double total = double(c.slf->voxels() + c.slf->completed_voxels());
    ctx.metric("completed_voxels", double(c.voxels));
    ctx.metric("completed_fraction", total > 0 ? double(c.voxels) / total : 0.0);
    ctx.metric("unseen_point_fraction", c.points ? double(c.unseen_points) / double(c.points) : 0.0);
    ctx.metric("outside_cube_fraction", c.points ? double(c.outside_points) / double(c.points) : 0.0);
    ctx.metric("rays", double(c.rays));
    ctx.metric("mean_completed_radiance", (c.mean_radiance.x + c.mean_radiance.y + c.mean_radiance.z) / 3.0);
    if (c.outside_points > c.points / 20)
      ctx.warn(std::to_string(c.outside_points) + " of " + std::to_string(c.points) +
               " surface points lie outside the surface light field's cube (the observed hits' bounds): their light stays 0");
    ctx.info("completed " + std::to_string(c.voxels) + " voxels no view saw (" + std::to_string(c.slf->voxels()) +
             " observed)");
    ctx.metric("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ctx.output("slf", std::shared_ptr<const SurfaceLightField>(std::move(c.slf)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_complete_slf_node);
}  // namespace iif::ipt
