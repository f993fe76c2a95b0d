#include "render/brdf.h"

namespace iif {
namespace {

constexpr float kMinRoughness = 0.02f;
inline float clamp_roughness(float r) { return std::clamp(std::isfinite(r) ? r : 1.0f, kMinRoughness, 1.0f); }

// Both lobes' densities (solid angle) for a pair of directions above the horizon.
inline float sin2_between(const Vec3f& n, const Vec3f& h) {
  Vec3f c = cross(n, h);
  return dot(c, c);
}

inline float lobe_pdf(float nl, float nh, float sin2h, float vh, float r) {
  float pdf_cos = nl * kInvPi;
  float pdf_ggx = vh > 0 ? ggx_D_sin2(nh, sin2h, r) * nh / (4.0f * vh) : 0.0f;
  return 0.5f * pdf_cos + 0.5f * pdf_ggx;
}

}  // namespace

float ggx_D_sin2(float n_dot_h, float sin2_h, float roughness) {
  if (n_dot_h <= 0) return 0;
  float r = clamp_roughness(roughness);
  float a2 = r * r * r * r;  // alpha = r^2
  float c = std::min(n_dot_h, 1.0f);
  // (n.h)^2 (a^2 - 1) + 1 written as sin^2 + cos^2 a^2: no cancellation near the peak.
  float d = std::max(sin2_h, 0.0f) + c * c * a2;
  return a2 / (kPi * d * d);
}

float ggx_D(float n_dot_h, float roughness) {
  float c = std::min(n_dot_h, 1.0f);
  return ggx_D_sin2(c, (1.0f - c) * (1.0f + c), roughness);  // (1 - c) is exact for c near 1
}

float smith_G1(float n_dot_x, float roughness) {
  if (n_dot_x <= 0) return 0;
  float r = clamp_roughness(roughness);
  float k = (r + 1.0f) * (r + 1.0f) * 0.125f;
  return n_dot_x / (n_dot_x * (1.0f - k) + k);
}

Vec3f schlick_F(const Vec3f& f0, float v_dot_h) {
  float m = 1.0f - clamp01(v_dot_h);
  float m2 = m * m;
  float w = m2 * m2 * m;
  return f0 + (Vec3f(1.0f) - f0) * w;
}

Vec3f brdf_eval_pdf(const BrdfParams& p, const Vec3f& n, const Vec3f& wo, const Vec3f& wi, float& pdf) {
  pdf = 0;
  float nl = dot(n, wi), nv = dot(n, wo);
  if (nl <= 0 || nv <= 0) return Vec3f(0.0f);
  float r = clamp_roughness(p.roughness);
  float m = clamp01(p.metallic);
  Vec3f kd = p.albedo * (1.0f - m);
  Vec3f f0 = Vec3f(0.04f * (1.0f - m)) + p.albedo * m;
  Vec3f h = normalize(wi + wo);
  float nh = dot(n, h), vh = dot(wo, h);
  float D = ggx_D_sin2(nh, sin2_between(n, h), r);
  float G = smith_G1(nl, r) * smith_G1(nv, r);
  Vec3f F = schlick_F(f0, vh);
  pdf = 0.5f * nl * kInvPi + (vh > 0 ? 0.5f * D * nh / (4.0f * vh) : 0.0f);
  return kd * kInvPi + F * (std::max(p.specular, 0.0f) * D * G / (4.0f * nl * nv));
}

Vec3f brdf_eval(const BrdfParams& p, const Vec3f& n, const Vec3f& wo, const Vec3f& wi) {
  float pdf;
  return brdf_eval_pdf(p, n, wo, wi, pdf);
}

float brdf_pdf(const BrdfParams& p, const Vec3f& n, const Vec3f& wo, const Vec3f& wi) {
  float nl = dot(n, wi), nv = dot(n, wo);
  if (nl <= 0 || nv <= 0) return 0;
  Vec3f h = normalize(wi + wo);
  return lobe_pdf(nl, dot(n, h), sin2_between(n, h), dot(wo, h), clamp_roughness(p.roughness));
}

Vec3f sample_cosine_hemisphere(float u1, float u2) {
  float r = std::sqrt(u1), phi = 2.0f * kPi * u2;
  return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u1))};
}

Vec3f sample_ggx_half(float u1, float u2, float roughness) {
  float r = clamp_roughness(roughness);
  float a2 = r * r * r * r;
  // Inverse CDF of D(h) cos(theta_h): cos^2 = (1 - u) / (1 + (a^2 - 1) u).
  float cos2 = (1.0f - u1) / (1.0f + (a2 - 1.0f) * u1);
  float cos_t = std::sqrt(std::max(0.0f, cos2));
  float sin_t = std::sqrt(std::max(0.0f, 1.0f - cos2));
  float phi = 2.0f * kPi * u2;
  return {sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t};
}

bool brdf_sample(const BrdfParams& p, const Vec3f& n, const Vec3f& wo, float u1, float u2, float u_lobe,
                 BrdfSample& out) {
  float nv = dot(n, wo);
  if (nv <= 0) return false;
  Frame frame(n);
  Vec3f wi;
  if (u_lobe < 0.5f) {
    wi = frame.to_world(sample_cosine_hemisphere(u1, u2));
  } else {
    Vec3f h = frame.to_world(sample_ggx_half(u1, u2, p.roughness));
    wi = h * (2.0f * dot(wo, h)) - wo;
  }
  wi = normalize(wi);
  float nl = dot(n, wi);
  if (nl <= 0) return false;
  out.wi = wi;
  Vec3f f = brdf_eval_pdf(p, n, wo, wi, out.pdf);
  if (!(out.pdf > 0) || !std::isfinite(out.pdf)) return false;
  out.weight = f * (nl / out.pdf);
  return is_finite(out.weight);
}

}  // namespace iif
