#include "learn/laplace.h"

#include <algorithm>
#include <cmath>

namespace iif {

float laplace_kl(float mu_p, float b_p, float mu_q, float b_q, float grad[4]) {
  const float diff = mu_q - mu_p;
  const float delta = std::fabs(diff);
  const float r = b_p / b_q;
  const float em1 = std::expm1(-delta / b_p);  // e^{-Δ/b_p} − 1, accurate near 0
  const float kl = ((r - 1.0f) - std::log1p(r - 1.0f)) + (delta / b_q + r * em1);
  if (grad) {
    const float sgn = diff > 0.0f ? 1.0f : (diff < 0.0f ? -1.0f : 0.0f);
    const float dmu_q = sgn * (-em1) / b_q;
    grad[0] = -dmu_q;
    grad[1] = (-1.0f + r * (em1 + 1.0f) * (1.0f + delta / b_p)) / b_p;
    grad[2] = dmu_q;
    grad[3] = (1.0f - r - delta / b_q - r * em1) / b_q;
  }
  return kl;
}

size_t sanitize_unit(float* values, size_t n) {
  size_t bad = 0;
  for (size_t i = 0; i < n; ++i) {
    float v = values[i];
    if (!std::isfinite(v)) {
      ++bad;
      v = v > 0.0f ? 1.0f : 0.0f;  // +Inf -> 1; -Inf and NaN -> 0
    }
    values[i] = std::clamp(v, 0.0f, 1.0f);
  }
  return bad;
}

void transform_candidates_backward(const float* cand, int K, const uint8_t* pass, const float* dxbar,
                                   float* dalbedo, float* drough, float* dmetal) {
  for (int k = 0; k < K; ++k) {
    const float* c = cand + k * kChannels;
    const float* d = dxbar + k * kChannels;
    const uint8_t* p = pass + k * kChannels;
    float* dT = dalbedo + k * 12;
    for (int i = 0; i < 3; ++i) {
      if (!p[i]) continue;
      dT[4 * i] += d[i] * c[0];
      dT[4 * i + 1] += d[i] * c[1];
      dT[4 * i + 2] += d[i] * c[2];
      dT[4 * i + 3] += d[i];
    }
    if (p[3]) {
      drough[2 * k] += d[3] * c[3];
      drough[2 * k + 1] += d[3];
    }
    if (p[4]) {
      dmetal[2 * k] += d[4] * c[4];
      dmetal[2 * k + 1] += d[4];
    }
  }
}

void reference_backward(const float* xbar, const float* w, int K, float tau_logit, const ReferenceLaplace& ref,
                        const float dmu[kChannels], const float db[kChannels], float* dxbar, float* dlogits) {
  float dw[kMaxCandidates * kGroups] = {};
  for (int c = 0; c < kChannels; ++c) {
    const int g = group_of(c);
    float dmu_total = dmu[c];
    if (!ref.floored[c] && db[c] != 0.0f) {
      const int ks = ref.median_k[c];
      const float diff = xbar[ks * kChannels + c] - ref.mu[c];
      const float s = diff > 0.0f ? 1.0f : (diff < 0.0f ? -1.0f : 0.0f);
      dxbar[ks * kChannels + c] += db[c] * s;
      dmu_total -= db[c] * s;
    }
    for (int k = 0; k < K; ++k) {
      dxbar[k * kChannels + c] += w[k * kGroups + g] * dmu_total;
      dw[k * kGroups + g] += dmu_total * xbar[k * kChannels + c];
    }
  }
  const float inv_tau = 1.0f / floored_temperature(tau_logit);  // the τ reference_forward() used
  for (int g = 0; g < kGroups; ++g) {
    float dot = 0;
    for (int k = 0; k < K; ++k) dot += w[k * kGroups + g] * dw[k * kGroups + g];
    for (int k = 0; k < K; ++k) dlogits[k * kGroups + g] += inv_tau * w[k * kGroups + g] * (dw[k * kGroups + g] - dot);
  }
}

namespace {
inline float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }
constexpr int kMuRaw[kChannels] = {0, 1, 2, 6, 8};
constexpr int kScaleRaw[kChannels] = {3, 4, 5, 7, 9};
}  // namespace

void predict_heads(const float raw[10], PredictedLaplace& out) {
  for (int c = 0; c < kChannels; ++c) {
    const float s = sigmoid(raw[kMuRaw[c]]);
    out.mu[c] = c == 3 ? kRoughnessMin + (1.0f - kRoughnessMin) * s : s;
    out.b[c] = std::max(sigmoid(raw[kScaleRaw[c]]), kScaleFloor);
  }
}

void predict_heads_backward(const float raw[10], const float dmu[kChannels], const float db[kChannels], float draw[10]) {
  for (int c = 0; c < kChannels; ++c) {
    const float s = sigmoid(raw[kMuRaw[c]]);
    draw[kMuRaw[c]] = dmu[c] * s * (1.0f - s) * (c == 3 ? 1.0f - kRoughnessMin : 1.0f);
    const float t = sigmoid(raw[kScaleRaw[c]]);
    draw[kScaleRaw[c]] = db[c] * t * (1.0f - t);  // straight-through floor
  }
}

float label_loss(const float mu_pred[kChannels], const float* xbar, const float* logits, int K, float tau_logit,
                 float tau_err, float scale, float* dlogits, const ReferenceLaplace* ref, const float* w_ref) {
  // Floored as in reference_forward(), whose log-sum-exp this may reuse.
  const float inv_logit = 1.0f / floored_temperature(tau_logit), inv_err = 1.0f / floored_temperature(tau_err);
  float total = 0;
  for (int g = 0; g < kGroups; ++g) {
    const int c0 = g == 0 ? 0 : g + 2, c1 = g == 0 ? 3 : g + 3;
    float neg_e[kMaxCandidates], q[kMaxCandidates], w[kMaxCandidates];
    for (int k = 0; k < K; ++k) {
      float e = 0;
      for (int c = c0; c < c1; ++c) e += std::fabs(mu_pred[c] - xbar[k * kChannels + c]);
      neg_e[k] = -e / float(c1 - c0);
    }
    softmax_tempered(neg_e, 1, K, inv_err, q, 1);
    // log_softmax(z/τ) with log-sum-exp
    float lse;
    if (ref && w_ref) {
      lse = ref->lse[g];
      for (int k = 0; k < K; ++k) w[k] = w_ref[k * kGroups + g];
    } else {
      lse = softmax_tempered(logits + g, kGroups, K, inv_logit, w, 1);
    }
    float ce = 0;
    for (int k = 0; k < K; ++k) {
      const float logw = logits[k * kGroups + g] * inv_logit - lse;
      if (q[k] > 0.0f) ce -= q[k] * logw;
    }
    total += ce;
    if (dlogits)
      for (int k = 0; k < K; ++k) dlogits[k * kGroups + g] += scale * inv_logit * (w[k] - q[k]);
  }
  return total;
}

float identity_regularizer(const float* T, const float* rough, const float* metal, float scale, float* dT,
                           float* drough, float* dmetal) {
  float r = 0;
  float G[3][3];  // A Aᵀ − I
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const float a = T[4 * i + j] - (i == j ? 1.0f : 0.0f);
      r += a * a;
      float m = 0;
      for (int k = 0; k < 3; ++k) m += T[4 * i + k] * T[4 * j + k];
      G[i][j] = m - (i == j ? 1.0f : 0.0f);
      r += G[i][j] * G[i][j];
    }
    r += T[4 * i + 3] * T[4 * i + 3];
  }
  r += (rough[0] - 1.0f) * (rough[0] - 1.0f) + rough[1] * rough[1];
  r += (metal[0] - 1.0f) * (metal[0] - 1.0f) + metal[1] * metal[1];
  if (dT) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        float ga = 0;  // (G A)_ij, G symmetric
        for (int k = 0; k < 3; ++k) ga += G[i][k] * T[4 * k + j];
        dT[4 * i + j] += scale * (2.0f * (T[4 * i + j] - (i == j ? 1.0f : 0.0f)) + 4.0f * ga);
      }
      dT[4 * i + 3] += scale * 2.0f * T[4 * i + 3];
    }
    drough[0] += scale * 2.0f * (rough[0] - 1.0f);
    drough[1] += scale * 2.0f * rough[1];
    dmetal[0] += scale * 2.0f * (metal[0] - 1.0f);
    dmetal[1] += scale * 2.0f * metal[1];
  }
  return r;
}

}  // namespace iif
