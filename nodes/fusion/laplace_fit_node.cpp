// fusion.laplace_fit — per-pixel Laplace reference distributions (docs/method.md §4)
// -----------------------------------------------------------------------------------------
// w_k = softmax_k(z / τ) (albedo's weight shared by RGB), μ_ref = Σ w_k x̄_k,
// b_ref = max(lower-median_k |x̄_k − μ_ref|, 0.01), per pixel and channel, from the transformed
// candidates x̄. Output: MaterialMaps per view (albedo/roughness/metallic = μ_ref,
// *_scale = b_ref, background 0) — the distribution-matching targets, and (as their mean)
// the "parametric model only" baseline (fusion.parametric_only uses the same code).
#include "fusion/laplace.h"
#include "iif/param_binding.h"
#include "iif/registry.h"

namespace iif {
namespace {

struct LaplaceFitOptions {
  float temperature = 1.0f;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<LaplaceFitOptions>& laplace_fit_params() {
  static const auto params = ParamBinder<LaplaceFitOptions>().param_float(
      "temperature", &LaplaceFitOptions::temperature, 1e-6, 1e6, "softmax temperature of the assignment logits");
  return params;
}

NodeDef make_laplace_fit() {
  NodeSchema s("fusion.laplace_fit", 1, "per-pixel Laplace reference (mixture mean, median abs deviation) per view");
  s.input("candidates", "Candidates")
      .input("segments", "Segments")
      .input("alignment", "Alignment")
      .output("reference", "MaterialMaps", "mu_ref in the value maps, b_ref in the scale maps");
  laplace_fit_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto c = ctx.require<Candidates>("candidates");
    auto seg = ctx.require<Segments>("segments");
    auto a = ctx.require<Alignment>("alignment");
    const LaplaceFitOptions o = laplace_fit_params().fill(ctx);
    try {
      ctx.output("reference", std::make_shared<MaterialMaps>(
                                  laplace_reference_maps(*c, *seg, *a, o.temperature)));
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_laplace_fit);
}  // namespace iif
