// The parametric model of METHOD §2–3: affine transforms of candidates into the base space and
// the per-pixel Laplace reference distribution (mixture mean + lower-median absolute deviation).
// Shared by the `fusion.laplace_fit` node and the "parametric model only" baseline.
#pragma once
#include <algorithm>
#include <cmath>

#include "core/math.h"
#include "fusion/alignment.h"
#include "fusion/candidates.h"
#include "fusion/material_maps.h"
#include "fusion/segments.h"

namespace iif {

constexpr float kLaplaceScaleFloor = 0.01f;  // METHOD §3: b_ref >= 0.01
constexpr float kBaseRoughnessMin = 0.02f;

// ā = clamp(A·a + t, 0, 1) with T = [A | t] row-major 3x4.
inline Vec3f apply_albedo_transform(const float* T, const Vec3f& a) {
  Vec3f o;
  for (int r = 0; r < 3; ++r)
    o[r] = std::clamp(T[r * 4] * a.x + T[r * 4 + 1] * a.y + T[r * 4 + 2] * a.z + T[r * 4 + 3], 0.0f, 1.0f);
  return o;
}
// r̄ = clamp(α·r + β, 0.02, 1); m̄ = clamp(α·m + β, 0, 1).
inline float apply_roughness_transform(const float* T, float r) {
  return std::clamp(T[0] * r + T[1], kBaseRoughnessMin, 1.0f);
}
inline float apply_metallic_transform(const float* T, float m) { return std::clamp(T[0] * m + T[1], 0.0f, 1.0f); }

// w_k = softmax_k(z_k / tau) with z read at z[k * stride]; stable (max subtracted), tau floored
// at 1e-6 so that annealing cannot divide by zero. Non-finite logits count as -inf; all
// non-finite gives uniform weights.
void softmax_weights(const float* z, int stride, int K, float tau, float* w);

// Lower middle of n values (sorted index (n-1)/2), as torch.median; reorders v.
float lower_median(float* v, int n);

// One pixel: x = transformed candidates [K][5] (albedo RGB, roughness, metallic), w = weights
// [K][3] (groups albedo, roughness, metallic). mu = Σ w x; b = max(lower_median |x − mu|, 0.01).
// scratch needs K floats.
void laplace_reference(const float* x, const float* w, int K, float* mu, float* b, float* scratch);

// The transformed candidates of one pixel of segment s, into x [K][5] (decoded from 8 bits).
void transformed_candidates(const Candidates& c, const Alignment& a, size_t view, int x, int y, int segment,
                            float* out);

// Reference distributions for every pixel of every view: albedo/roughness/metallic hold mu_ref,
// the *_scale images b_ref; background (segment -1) is 0. Multithreaded, deterministic.
MaterialMaps laplace_reference_maps(const Candidates& c, const Segments& s, const Alignment& a, float temperature);

}  // namespace iif
