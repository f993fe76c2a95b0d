// fusion.raw_candidate — aggregation baseline: one raw candidate, no fusion
// -----------------------------------------------------------------------------------------
// The field answers a query for view v with candidate `index` of view v at the pixel the point
// projects to (the per-view evaluation protocol); for a novel camera (view -1) with the first
// view that sees the point. 3D-inconsistent by construction: this is the floor of the ablation.
#include "fusion/baseline_fields.h"
#include "fusion/fusion_slot.h"
#include "iif/param_binding.h"
#include "iif/registry.h"

namespace iif {
namespace {

struct RawCandidateOptions {
  int index = 0;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<RawCandidateOptions>& raw_candidate_params() {
  static const auto params = ParamBinder<RawCandidateOptions>().param_int(
      "index", &RawCandidateOptions::index, 0, 1023, "which candidate (0-based, in sorted order)");
  return params;
}

NodeDef make_raw_candidate() {
  NodeSchema s = fusion_slot_schema("fusion.raw_candidate", 1, "baseline: one raw candidate per view, unfused",
                                    {"scene", "gbuffers", "candidates", "segments"});
  raw_candidate_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto g = ctx.require<GBuffers>("gbuffers");
    auto c = ctx.require<Candidates>("candidates");
    auto seg = ctx.require<Segments>("segments");
    const int k = raw_candidate_params().fill(ctx).index;
    if (k >= c->K)
      throw NodeError("parameter 'index' = " + std::to_string(k) + " but only K = " + std::to_string(c->K) +
                      " candidates were imported");
    try {
      ctx.output("field", per_view_field(*scene, *g, "raw candidate " + std::to_string(k), raw_candidate_maps(*c, k)));
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
    pass_alignment(ctx, int(seg->size()), c->K);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_raw_candidate);
}  // namespace iif
