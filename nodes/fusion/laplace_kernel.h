// The reference distribution of docs/method.md §3–4, forward only, for one pixel or training ray:
//   candidate transforms  x̄ = clamp(affine(x))                      (transform_candidates)
//   mixture weights       w = softmax(z / τ) with log-sum-exp         (softmax_tempered)
//   reference Laplace     μ_ref = Σ w x̄, b_ref = max(lower-median |x̄ − μ_ref|, 0.01)
//                                                                      (reference_forward)
// This is the one implementation of that pass. fusion.laplace_fit and fusion.parametric_only
// reach it through laplace_reference_maps() (fusion/laplace.h); the NGP trainer calls it per ray
// through learn/laplace.h, which adds the hand-written backward passes on the ReferenceLaplace it
// returns. It lives in iif_fusion because iif_learn links iif_fusion, never the reverse.
// Channels are ordered albedo R, G, B, roughness, metallic; groups albedo, roughness, metallic
// (albedo's weight is shared by RGB).
#pragma once
#include <cstddef>
#include <cstdint>
#include <utility>

namespace iif {

constexpr int kChannels = 5;        // albedo RGB, roughness, metallic
constexpr int kGroups = 3;          // albedo, roughness, metallic
constexpr int kMaxCandidates = 64;  // K bound of the stack-buffered per-ray kernels (the trainer's limit)
constexpr float kScaleFloor = 0.01f;    // docs/method.md §4.2: b_ref >= 0.01 (and §5.1: every predicted b)
constexpr float kRoughnessMin = 0.02f;  // docs/method.md §3.1: r̄ = clamp(α r + β, 0.02, 1)

// The temperature floor of every softmax here (and of the label loss in learn/laplace.h): each τ
// the kernels divide by is max(τ, kMinTemperature); NaN becomes the floor. Why 1e-6:
// - the softmax is evaluated with log-sum-exp, so no τ > 0 overflows; the floor only has to keep
//   1/τ finite (τ = 0, denormal τ) and z/τ finite (it is for |z| < 3.4e32);
// - at 1e-6 the weights are already exactly one-hot in float for any logit gap above 1.04e-4
//   (exp(−gap/τ) underflows), so a lower floor could change nothing but near-ties;
// - it is the lower bound of the `temperature` parameter of fusion.laplace_fit and
//   fusion.parametric_only, and the annealing stress test of the trainer runs at exactly 1e-6.
// The trainer's schedule stops annealing earlier by default (NgpTrainConfig::tau_floor, node
// parameter fusion.ngp_match.tau_floor = 1e-3): that is a tuning choice of the schedule
// (docs/fusion-training.md), not a numerical guard, and it sits above this floor.
constexpr float kMinTemperature = 1e-6f;
inline float floored_temperature(float tau) { return tau >= kMinTemperature ? tau : kMinTemperature; }

constexpr int group_of(int channel) { return channel < 3 ? 0 : channel - 2; }

// cand [K][5] raw candidates in [0,1]; albedo [K][12] = [A | t] row-major, rough/metal [K][2] =
// (alpha, beta). xbar [K][5]; pass [K][5] = 1 where the clamp is inactive (gradient flows).
void transform_candidates(const float* cand, int K, const float* albedo, const float* rough, const float* metal,
                          float* xbar, uint8_t* pass);

// Temperature softmax over K logits of one group with log-sum-exp, given 1/τ (the caller floors
// τ). z points at logits[0][group] with the given stride; w receives the weights with w_stride.
// Non-finite logits are absent (weight 0); if every logit is absent the weights are uniform.
// Returns log Σ_k exp(z_k/τ) over the present logits (log K when none is).
float softmax_tempered(const float* z, int stride, int K, float inv_tau, float* w, int w_stride);

struct ReferenceLaplace {
  float mu[kChannels], b[kChannels];
  int median_k[kChannels];   // candidate whose deviation is the (lower-middle) median
  bool floored[kChannels];   // b was raised to the 0.01 floor
  float lse[kGroups];        // log Σ_k exp(z_k/τ) per group (reused by the label loss)
};
// xbar [K][5] transformed candidates, logits [K][3]; w [K][3] receives the softmax weights.
// τ is floored at kMinTemperature. The lower middle of an even K is taken (torch.median); ties
// resolve to the lower candidate index. This overload needs K <= kMaxCandidates.
void reference_forward(const float* xbar, const float* logits, int K, float tau_logit, float* w, ReferenceLaplace& ref);
// Any K >= 1: `deviations` is caller scratch of K entries.
void reference_forward(const float* xbar, const float* logits, int K, float tau_logit, float* w, ReferenceLaplace& ref,
                       std::pair<float, int>* deviations);

}  // namespace iif
