// The per-ray math of docs/method.md §3–5, forward and hand-written backward, one ray at a time:
//   candidate transforms  x̄ = clamp(affine(x))          (transform_candidates[_backward])
//   reference Laplace      μ_ref = Σ w x̄, b_ref = median|x̄ − μ_ref|   (reference_forward/backward)
//   predicted Laplace      sigmoid heads of the MLP       (predict_heads[_backward])
//   data loss              KL(p_ref ‖ p_pred), cancellation-free   (laplace_kl)
//   label loss             −Σ q log_softmax(z/τ_logit), q = stopgrad softmax(−e/τ_err)   (label_loss)
//   identity regulariser   R_a + R_r + R_m                 (identity_regularizer)
// The forward passes of the first two lines (and the channel constants, the softmax and the
// temperature floor kMinTemperature) are fusion/laplace_kernel.h, the one implementation that
// fusion.laplace_fit and fusion.parametric_only use too; this header adds the rest.
// Channels are ordered albedo R, G, B, roughness, metallic; groups albedo, roughness, metallic.
//
// Gradient conventions (docs/fusion-training.md):
// - clamps of the transformed candidates and the 0.01 floor of b_ref pass no gradient where
//   they are active (torch.clamp semantics, as the published code);
// - the 0.01 floor of the *predicted* scales is straight-through, so a scale head that dips
//   below the floor is never a dead unit;
// - the median passes its gradient to the selected (lower-middle) candidate and to μ_ref;
// - every temperature is floored at kMinTemperature, as in the forward pass.
#pragma once
#include <cstddef>
#include <cstdint>

#include "fusion/laplace_kernel.h"

namespace iif {

// KL(Laplace(mu_p, b_p) ‖ Laplace(mu_q, b_q)) evaluated as
// [(r−1) − log1p(r−1)] + [Δ/b_q + r·expm1(−Δ/b_p)], r = b_p/b_q, Δ = |mu_p − mu_q|.
// grad (may be null) receives d/d(mu_p, b_p, mu_q, b_q).
float laplace_kl(float mu_p, float b_p, float mu_q, float b_q, float grad[4] = nullptr);

// Replaces non-finite values (NaN -> 0, +Inf -> 1, -Inf -> 0) and clamps into [0, 1]; returns how
// many values were not finite. Decoded 8-bit candidates never need it; float inputs do.
size_t sanitize_unit(float* values, size_t n);

// Backward of transform_candidates() (fusion/laplace_kernel.h): adds dL/d(transform parameters)
// given dL/dxbar, using its clamp mask `pass`.
void transform_candidates_backward(const float* cand, int K, const uint8_t* pass, const float* dxbar,
                                   float* dalbedo, float* drough, float* dmetal);

// Backward of reference_forward() (fusion/laplace_kernel.h), given its weights w and ref: adds
// dL/dxbar [K][5] and dL/dlogits [K][3] given dL/dmu_ref, dL/db_ref. K <= kMaxCandidates.
void reference_backward(const float* xbar, const float* w, int K, float tau_logit, const ReferenceLaplace& ref,
                        const float dmu[kChannels], const float db[kChannels], float* dxbar, float* dlogits);

struct PredictedLaplace {
  float mu[kChannels], b[kChannels];
};
// raw [10] MLP outputs: mu_a(3), b_a(3), mu_r, b_r, mu_m, b_m.
void predict_heads(const float raw[10], PredictedLaplace& out);
void predict_heads_backward(const float raw[10], const float dmu[kChannels], const float db[kChannels], float draw[10]);

// Label loss summed over the 3 groups (the caller averages); adds scale · dloss/dlogits to
// dlogits [K][3] when it is not null. mu_pred enters only through the stop-gradient soft labels.
// `ref` (optional) is the reference_forward() of the same logits and τ_logit with its weights w:
// the label loss then reuses its softmax instead of recomputing it (same result, fewer exp).
float label_loss(const float mu_pred[kChannels], const float* xbar, const float* logits, int K, float tau_logit,
                 float tau_err, float scale, float* dlogits, const ReferenceLaplace* ref = nullptr,
                 const float* w = nullptr);

// R_a + R_r + R_m of one candidate's transforms; adds scale · dR into the gradients (may be null).
float identity_regularizer(const float* albedo, const float* rough, const float* metal, float scale, float* dalbedo,
                           float* drough, float* dmetal);

}  // namespace iif
