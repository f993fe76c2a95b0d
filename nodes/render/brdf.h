// The BRDF shared by every stage (docs/method.md §10): Cook-Torrance, metallic workflow, GGX with
// alpha = r^2, Schlick-GGX geometry with k = (r + 1)^2 / 8, Schlick Fresnel. Directions are unit
// vectors pointing away from the surface; n is the shading normal.
#pragma once
#include "core/math.h"

namespace iif {

struct BrdfParams {
  Vec3f albedo{0.5f};
  float roughness = 0.5f;  // clamped to [0.02, 1] by the functions below
  float metallic = 0.0f;
  // Scale of the specular lobe: 1 is docs/method.md §10 (the default everywhere); 0 leaves the pure
  // Lambert lobe kd/pi, which closed-form tests (furnace boxes) and diffuse-only stages need.
  float specular = 1.0f;
};

float ggx_D(float n_dot_h, float roughness);
// The same D from cos and sin^2 of the half-vector angle. For small roughness the peak is
// narrower than float spacing of cos near 1; sin^2 = |n x h|^2 keeps full precision there.
float ggx_D_sin2(float n_dot_h, float sin2_h, float roughness);
float smith_G1(float n_dot_x, float roughness);
Vec3f schlick_F(const Vec3f& f0, float v_dot_h);

// f(wo, wi) without the cosine; 0 below the horizon.
Vec3f brdf_eval(const BrdfParams& p, const Vec3f& n, const Vec3f& wo, const Vec3f& wi);
// brdf_eval and brdf_pdf of one pair of directions at once (they share h, D and the dot products).
Vec3f brdf_eval_pdf(const BrdfParams& p, const Vec3f& n, const Vec3f& wo, const Vec3f& wi, float& pdf);
// Solid-angle pdf of brdf_sample: 1/2 cosine lobe + 1/2 GGX half-vector lobe.
float brdf_pdf(const BrdfParams& p, const Vec3f& n, const Vec3f& wo, const Vec3f& wi);

struct BrdfSample {
  Vec3f wi;
  Vec3f weight;  // f * cos / pdf
  float pdf = 0;
};
// u1, u2 choose the direction, u_lobe the lobe. Returns false for a direction below the horizon.
bool brdf_sample(const BrdfParams& p, const Vec3f& n, const Vec3f& wo, float u1, float u2, float u_lobe,
                 BrdfSample& out);

inline float power_heuristic(float a, float b) {
  float a2 = a * a, b2 = b * b;
  return a2 + b2 > 0 ? a2 / (a2 + b2) : 0.0f;
}

// Sampling helpers shared with the light-transport cache.
Vec3f sample_cosine_hemisphere(float u1, float u2);  // local frame, z up; pdf = cos/pi
Vec3f sample_ggx_half(float u1, float u2, float roughness);  // local half vector; pdf_h = D * cos_h

}  // namespace iif
