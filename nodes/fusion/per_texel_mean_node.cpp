// fusion.per_texel_mean — aggregation baseline: candidates averaged in 3D
// -----------------------------------------------------------------------------------------
// Every G-buffer sample of every view drops the mean of its pixel's K raw candidates into the
// voxel it hits (sparse grid, `voxel_size` scene units; 0 = 1/128 of the largest extent of the
// hit points). Queries read the voxel, else the mean of the occupied 26 neighbours, else the
// object's mean. 3D-consistent, but blurred at the voxel size and biased by the candidates'
// per-view colour errors.
#include "fusion/baseline_fields.h"
#include "fusion/fusion_slot.h"
#include "iif/param_binding.h"
#include "iif/registry.h"

namespace iif {
namespace {

struct PerTexelMeanOptions {
  float voxel_size = 0.0f;  // 0: voxel_mean picks 1/128 of the scene extent
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<PerTexelMeanOptions>& per_texel_mean_params() {
  static const auto params = ParamBinder<PerTexelMeanOptions>().param_float(
      "voxel_size", &PerTexelMeanOptions::voxel_size, 0.0, 1e9, "voxel edge in scene units (0: 1/128 of the scene extent)");
  return params;
}

NodeDef make_per_texel_mean() {
  NodeSchema s = fusion_slot_schema("fusion.per_texel_mean", 1, "baseline: candidates averaged over a 3D voxel grid",
                                    {"scene", "gbuffers", "candidates", "segments"});
  per_texel_mean_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto g = ctx.require<GBuffers>("gbuffers");
    auto c = ctx.require<Candidates>("candidates");
    auto seg = ctx.require<Segments>("segments");
    int objects = int(scene->mesh.num_objects());
    for (const auto& sg : seg->segments) objects = std::max(objects, sg.object + 1);
    const PerTexelMeanOptions o = per_texel_mean_params().fill(ctx);
    std::shared_ptr<VoxelMeanField> f;
    try {
      f = voxel_mean(*c, *seg, *g, objects, o.voxel_size);
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
    ctx.metric("voxels", double(f->keys.size()));
    ctx.metric("voxel_size", f->voxel_size);
    ctx.output("field", f);
    pass_alignment(ctx, int(seg->size()), c->K);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_per_texel_mean);
}  // namespace iif
