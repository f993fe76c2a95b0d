// fusion.parametric_only — the parametric model (docs/method.md §4.3), no distribution matching
// -----------------------------------------------------------------------------------------
// The aligned candidates (input alignment: identity or the consensus init of
// fusion.affine_align, logits as given) fused per pixel by the Laplace mixture mean μ_ref; the
// scale heads hold b_ref. Like the raw baseline the field is per view: query(view) reads that
// view's μ_ref at the projected pixel; view -1 the first view that sees the point.
#include "fusion/baseline_fields.h"
#include "fusion/fusion_slot.h"
#include "fusion/laplace.h"
#include "iif/param_binding.h"
#include "iif/registry.h"

namespace iif {
namespace {

struct ParametricOnlyOptions {
  float temperature = 1.0f;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<ParametricOnlyOptions>& parametric_only_params() {
  static const auto params = ParamBinder<ParametricOnlyOptions>().param_float(
      "temperature", &ParametricOnlyOptions::temperature, 1e-6, 1e6, "softmax temperature of the assignment logits");
  return params;
}

NodeDef make_parametric_only() {
  NodeSchema s = fusion_slot_schema("fusion.parametric_only", 1,
                                    "baseline: aligned candidates fused by the Laplace mixture mean (no NGP)",
                                    {"scene", "gbuffers", "candidates", "segments"});
  parametric_only_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto g = ctx.require<GBuffers>("gbuffers");
    auto c = ctx.require<Candidates>("candidates");
    auto seg = ctx.require<Segments>("segments");
    auto a = ctx.input_as<Alignment>("alignment");
    auto identity = a ? nullptr : std::make_shared<Alignment>(Alignment::identity(int(seg->size()), c->K));
    const Alignment& align = a ? *a : *identity;
    const ParametricOnlyOptions o = parametric_only_params().fill(ctx);
    try {
      ctx.output("field", per_view_field(*scene, *g, "parametric (Laplace mixture mean)",
                                         laplace_reference_maps(*c, *seg, align, o.temperature)));
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
    pass_alignment(ctx, int(seg->size()), c->K);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_parametric_only);
}  // namespace iif
