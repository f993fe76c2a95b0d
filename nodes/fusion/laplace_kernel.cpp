#include "fusion/laplace_kernel.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "fusion/candidates.h"

namespace iif {

static_assert(kChannels == kCandidateChannels, "the kernel's channels are the stored candidate channels");

namespace {
inline float clamp_pass(float v, float lo, float hi, uint8_t& pass) {
  pass = (v >= lo && v <= hi) ? 1 : 0;
  return v < lo ? lo : (v > hi ? hi : v);
}
}  // namespace

void transform_candidates(const float* cand, int K, const float* albedo, const float* rough, const float* metal,
                          float* xbar, uint8_t* pass) {
  for (int k = 0; k < K; ++k) {
    const float* c = cand + k * kChannels;
    const float* T = albedo + k * 12;
    float* x = xbar + k * kChannels;
    uint8_t* p = pass + k * kChannels;
    for (int i = 0; i < 3; ++i) {
      const float v = T[4 * i] * c[0] + T[4 * i + 1] * c[1] + T[4 * i + 2] * c[2] + T[4 * i + 3];
      x[i] = clamp_pass(v, 0.0f, 1.0f, p[i]);
    }
    x[3] = clamp_pass(rough[2 * k] * c[3] + rough[2 * k + 1], kRoughnessMin, 1.0f, p[3]);
    x[4] = clamp_pass(metal[2 * k] * c[4] + metal[2 * k + 1], 0.0f, 1.0f, p[4]);
  }
}

float softmax_tempered(const float* z, int stride, int K, float inv_tau, float* w, int w_stride) {
  float zmax = -INFINITY;
  bool any = false;
  for (int k = 0; k < K; ++k) {
    const float zk = z[k * stride];
    if (!std::isfinite(zk)) continue;
    any = true;
    zmax = std::max(zmax, zk * inv_tau);
  }
  if (!any) {
    for (int k = 0; k < K; ++k) w[k * w_stride] = 1.0f / K;
    return std::log(float(K));
  }
  if (!std::isfinite(zmax)) zmax = 0.0f;  // z/τ overflowed (|z| > 3.4e32 at the floor)
  float sum = 0;
  for (int k = 0; k < K; ++k) {
    const float zk = z[k * stride];
    const float e = std::isfinite(zk) ? std::exp(zk * inv_tau - zmax) : 0.0f;
    w[k * w_stride] = e;
    sum += e;
  }
  const float inv = sum > 0.0f ? 1.0f / sum : 0.0f;
  for (int k = 0; k < K; ++k) w[k * w_stride] *= inv;
  return zmax + std::log(sum);
}

namespace {
// The lower-middle median of K deviations d with its candidate: what std::nth_element selects on
// the (deviation, candidate) pairs, ties to the lower candidate — the one pair with exactly `mid`
// pairs ordered before it. For K up to 32 (the trainer's is 16) counting each pair's rank, K²
// compares without a branch, is cheaper than nth_element's data-dependent branches (a profiled
// part of every training ray's reference); the same pair is selected, so results are bit for bit
// nth_element's. No rank hits `mid` only when a NaN breaks the order: then nth_element decides.
inline std::pair<float, int> lower_median(const float* d, int K, int mid, std::pair<float, int>* scratch) {
  if (K <= 32) {
    for (int k = 0; k < K; ++k) {
      const float dk = d[k];
      int before = 0;
      for (int j = 0; j < k; ++j) before += d[j] <= dk ? 1 : 0;  // an equal deviation of a lower candidate
      for (int j = k + 1; j < K; ++j) before += d[j] < dk ? 1 : 0;
      if (before == mid) return {dk, k};
    }
  }
  for (int k = 0; k < K; ++k) scratch[k] = {d[k], k};
  std::nth_element(scratch, scratch + mid, scratch + K);
  return scratch[mid];
}

// Inlined into both overloads, so the stack-buffered one (the trainer's) costs no extra call.
inline void reference_forward_impl(const float* xbar, const float* logits, int K, float tau_logit, float* w,
                                   ReferenceLaplace& ref, std::pair<float, int>* dev) {
  const float inv_tau = 1.0f / floored_temperature(tau_logit);
  for (int g = 0; g < kGroups; ++g) ref.lse[g] = softmax_tempered(logits + g, kGroups, K, inv_tau, w + g, kGroups);
  const int mid = (K - 1) / 2;  // lower middle for even K (torch.median)
  float stack[kMaxCandidates];
  std::vector<float> heap;  // only for K above the trainer's bound
  float* deviation = stack;
  if (K > kMaxCandidates) {
    heap.resize(size_t(K));
    deviation = heap.data();
  }
  for (int c = 0; c < kChannels; ++c) {
    const int g = group_of(c);
    float mu = 0;
    for (int k = 0; k < K; ++k) mu += w[k * kGroups + g] * xbar[k * kChannels + c];
    ref.mu[c] = mu;
    // Deviations; their median pair breaks ties to the lower candidate index, deterministically.
    for (int k = 0; k < K; ++k) deviation[k] = std::fabs(xbar[k * kChannels + c] - mu);
    const std::pair<float, int> median = lower_median(deviation, K, mid, dev);
    ref.median_k[c] = median.second;
    ref.floored[c] = !(median.first >= kScaleFloor);
    ref.b[c] = ref.floored[c] ? kScaleFloor : median.first;
  }
}
}  // namespace

void reference_forward(const float* xbar, const float* logits, int K, float tau_logit, float* w, ReferenceLaplace& ref) {
  std::pair<float, int> dev[kMaxCandidates];
  reference_forward_impl(xbar, logits, K, tau_logit, w, ref, dev);
}

void reference_forward(const float* xbar, const float* logits, int K, float tau_logit, float* w, ReferenceLaplace& ref,
                       std::pair<float, int>* deviations) {
  reference_forward_impl(xbar, logits, K, tau_logit, w, ref, deviations);
}

}  // namespace iif
