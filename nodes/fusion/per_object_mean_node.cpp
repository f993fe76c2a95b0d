// fusion.per_object_mean — aggregation baseline: one material per object
// -----------------------------------------------------------------------------------------
// The mean of every candidate over every pixel of every view that shows the object (raw,
// unaligned). No texture survives; per-object colour errors average out only partially.
#include "fusion/baseline_fields.h"
#include "fusion/fusion_slot.h"
#include "iif/registry.h"

namespace iif {
namespace {

NodeDef make_per_object_mean() {
  NodeSchema s = fusion_slot_schema("fusion.per_object_mean", 1, "baseline: mean of all candidates per object",
                                    {"scene", "candidates", "segments"});
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto c = ctx.require<Candidates>("candidates");
    auto seg = ctx.require<Segments>("segments");
    int objects = int(scene->mesh.num_objects());
    for (const auto& sg : seg->segments) objects = std::max(objects, sg.object + 1);
    auto f = std::make_shared<PerObjectField>();
    try {
      f->means = per_object_mean(*c, *seg, objects);
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
    ctx.output("field", f);
    pass_alignment(ctx, int(seg->size()), c->K);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_per_object_mean);
}  // namespace iif
