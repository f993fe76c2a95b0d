// fusion.affine_align — the per-(segment, candidate) affine transforms (docs/method.md §3)
// -----------------------------------------------------------------------------------------
// Albedo [A | t] (3x4), roughness and metallic (α, β), and the assignment logits z = 0 of §3.
//   init = "identity":  the published initialisation.
//   init = "consensus": closed-form ridge least squares of each candidate against a robust
//                       cross-view per-object consensus (fusion/alignment_init.h), pulled toward
//                       identity by `ridge`; distribution matching still regularises toward
//                       identity (R_a, R_r, R_m). Measured in docs/results.md.
#include "fusion/alignment_init.h"
#include "iif/param_binding.h"
#include "iif/registry.h"

namespace iif {
namespace {

struct AffineAlignOptions {
  bool consensus = true;  // init: consensus_alignment, else identity
  double ridge = 0.01;
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<AffineAlignOptions>& affine_align_params() {
  using O = AffineAlignOptions;
  static const auto params =
      ParamBinder<O>()
          .param_enum("init", &O::consensus, {{"identity", false}, {"consensus", true}},
                      "identity (published) or closed-form fit against a robust per-object consensus")
          .param_float("ridge", &O::ridge, 0.0, 1e6, "consensus init: pull toward identity, per segment pixel");
  return params;
}

NodeDef make_affine_align() {
  NodeSchema s("fusion.affine_align", 1, "per-(segment, candidate) affine transforms into the base space, logits 0");
  s.input("candidates", "Candidates")
      .input("segments", "Segments")
      .output("alignment", "Alignment");
  affine_align_params().declare(s);
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto c = ctx.require<Candidates>("candidates");
    auto seg = ctx.require<Segments>("segments");
    const AffineAlignOptions o = affine_align_params().fill(ctx);
    std::shared_ptr<Alignment> a;
    try {
      if (!o.consensus)
        a = std::make_shared<Alignment>(Alignment::identity(int(seg->size()), c->K));
      else
        a = std::make_shared<Alignment>(consensus_alignment(*c, *seg, o.ridge));
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
    // How far the init moved from identity (mean ‖A − I‖_F + |t|), for the report.
    double dev = 0;
    for (size_t i = 0; i < size_t(a->S) * a->K; ++i) {
      const float* T = &a->albedo[i * 12];
      double d = 0;
      for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 4; ++col) {
          const double e = T[r * 4 + col] - (r == col ? 1.0 : 0.0);
          d += e * e;
        }
      dev += std::sqrt(d);
    }
    ctx.metric("albedo_deviation", (a->S > 0 && a->K > 0) ? dev / (double(a->S) * a->K) : 0.0);
    ctx.output("alignment", a);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_affine_align);
}  // namespace iif
