#include "synth/procedural.h"

#include <cmath>

#include "core/rng.h"

namespace iif::synth {
namespace {

float fade(float t) { return t * t * t * (t * (t * 6 - 15) + 10); }
float lerp(float a, float b, float t) { return a + (b - a) * t; }
Vec3f mix(const Vec3f& a, const Vec3f& b, float t) { return a + (b - a) * t; }
float fract(float x) { return x - std::floor(x); }
float smoothstep(float e0, float e1, float x) {
  float t = clamp01((x - e0) / (e1 - e0));
  return t * t * (3 - 2 * t);
}

// Two in-plane coordinates: the world axes perpendicular to the normal's dominant axis.
Vec2f planar(const Vec3f& p, const Vec3f& n) {
  float ax = std::fabs(n.x), ay = std::fabs(n.y), az = std::fabs(n.z);
  if (az >= ax && az >= ay) return {p.x, p.y};
  if (ax >= ay) return {p.y, p.z};
  return {p.x, p.z};
}

Vec3f clamp_albedo(const Vec3f& c) {
  return {std::clamp(c.x, 0.02f, 0.95f), std::clamp(c.y, 0.02f, 0.95f), std::clamp(c.z, 0.02f, 0.95f)};
}

}  // namespace

float cell_hash(int32_t x, int32_t y, int32_t z, uint32_t seed) {
  uint32_t h = lowbias32(uint32_t(x) * 0x8da6b343U ^ lowbias32(uint32_t(y) * 0xd8163841U ^
                                                               lowbias32(uint32_t(z) * 0xcb1ab31fU ^ seed)));
  return float(h >> 8) * 0x1p-24f;
}

float value_noise(const Vec3f& p, uint32_t seed) {
  float fx = std::floor(p.x), fy = std::floor(p.y), fz = std::floor(p.z);
  auto ix = int32_t(fx), iy = int32_t(fy), iz = int32_t(fz);
  float tx = fade(p.x - fx), ty = fade(p.y - fy), tz = fade(p.z - fz);
  float c[2][2][2];
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) c[dz][dy][dx] = cell_hash(ix + dx, iy + dy, iz + dz, seed);
  float y0 = lerp(lerp(c[0][0][0], c[0][0][1], tx), lerp(c[0][1][0], c[0][1][1], tx), ty);
  float y1 = lerp(lerp(c[1][0][0], c[1][0][1], tx), lerp(c[1][1][0], c[1][1][1], tx), ty);
  return lerp(y0, y1, tz);
}

float fbm(const Vec3f& p, int octaves, uint32_t seed) {
  float sum = 0, amp = 0.5f, norm = 0, freq = 1;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * value_noise(p * freq, seed + 977u * uint32_t(o));
    norm += amp;
    amp *= 0.5f;
    freq *= 2.03f;
  }
  return sum / norm;
}

const char* to_string(Pattern p) {
  switch (p) {
    case Pattern::Solid: return "solid";
    case Pattern::Tiles: return "tiles";
    case Pattern::Stripes: return "stripes";
    case Pattern::Planks: return "planks";
    case Pattern::Wood: return "wood";
    case Pattern::Print: return "print";
    case Pattern::Checker: return "checker";
    case Pattern::Marble: return "marble";
  }
  return "?";
}

PatternSample eval_pattern(const PatternSpec& s, const Vec3f& position, const Vec3f& normal) {
  const Vec3f p = position - s.origin;
  const float inv = 1.0f / std::max(s.scale, 1e-3f);
  PatternSample out;
  out.roughness = s.roughness;
  out.metallic = s.metallic;
  switch (s.type) {
    case Pattern::Solid: {
      float n = fbm(p * 6.0f, 3, s.seed);
      out.albedo = s.color_a * (0.92f + 0.16f * n);
      break;
    }
    case Pattern::Tiles: {
      Vec2f q = planar(p, normal);
      float u = q.x * inv, v = q.y * inv;
      auto cu = int32_t(std::floor(u)), cv = int32_t(std::floor(v));
      float fu = u - float(cu), fv = v - float(cv);
      const float grout = 0.06f;
      bool in_grout = fu < grout || fv < grout;
      float h = cell_hash(cu, cv, 0, s.seed);
      Vec3f tile = mix(s.color_a, s.color_b, h) * (0.9f + 0.2f * fbm(p * 25.0f, 2, s.seed + 1));
      out.albedo = in_grout ? s.color_c : tile;
      out.roughness = in_grout ? s.roughness_b : s.roughness;
      break;
    }
    case Pattern::Stripes: {
      Vec2f q = planar(p, normal);
      float u = fract(q.x * inv);
      bool band = u < 0.5f;
      bool pin = std::fabs(u - 0.5f) < 0.04f || u < 0.04f;
      out.albedo = pin ? s.color_c : (band ? s.color_a : s.color_b);
      out.albedo *= 0.94f + 0.12f * value_noise(p * 40.0f, s.seed);
      out.roughness = band ? s.roughness : s.roughness_b;
      break;
    }
    case Pattern::Planks: {
      Vec2f q = planar(p, normal);
      float w = q.y * inv;  // plank index across its width
      auto row = int32_t(std::floor(w));
      float along = q.x + 1.7f * cell_hash(row, 7, 0, s.seed);  // staggered plank ends
      auto col = int32_t(std::floor(along / (5.0f * s.scale)));
      float tone = cell_hash(row, col, 1, s.seed);
      float grain = fbm(Vec3f(along * 2.0f, w * 30.0f, 0.5f) , 4, s.seed + 3);
      float rings = 0.5f + 0.5f * std::sin(40.0f * grain + along * 3.0f);
      Vec3f wood = mix(s.color_a, s.color_b, 0.35f * tone + 0.65f * rings * rings);
      float fw = w - float(row), fa = along / (5.0f * s.scale) - float(col);
      bool seam = fw < 0.04f || fa < 0.008f;
      out.albedo = seam ? s.color_c : wood;
      out.roughness = lerp(s.roughness, s.roughness_b, rings);
      break;
    }
    case Pattern::Wood: {
      float r = std::sqrt(p.x * p.x + p.y * p.y) * inv * 6.0f;
      float n = fbm(p * Vec3f(3.0f, 3.0f, 0.6f) * inv, 4, s.seed);
      float ring = fract(r + 4.0f * n);
      float t = smoothstep(0.0f, 0.7f, ring) * (1.0f - smoothstep(0.7f, 1.0f, ring));
      out.albedo = mix(s.color_b, s.color_a, t);
      out.roughness = lerp(s.roughness_b, s.roughness, t);
      break;
    }
    case Pattern::Print: {
      Vec2f q = planar(p, normal);
      float u = q.x * inv, v = q.y * inv;
      auto cu = int32_t(std::floor(u)), cv = int32_t(std::floor(v));
      float fu = u - float(cu) - 0.5f, fv = v - float(cv) - 0.5f;
      float h = cell_hash(cu, cv, 2, s.seed), h2 = cell_hash(cu, cv, 3, s.seed);
      bool diamond = h2 < 0.5f;
      float d = diamond ? std::fabs(fu) + std::fabs(fv) : std::sqrt(fu * fu + fv * fv);
      float radius = 0.2f + 0.22f * h;
      // A diagonal band every few cells gives the print a second, larger-scale structure.
      bool band = fract((u + v) * 0.25f) < 0.18f;
      Vec3f motif = h < 0.33f ? s.color_a : (h < 0.66f ? s.color_b : s.color_c);
      Vec3f ground = band ? s.color_c * 0.6f + Vec3f(0.25f) : Vec3f(0.82f, 0.8f, 0.74f);
      out.albedo = d < radius ? motif : ground;
      break;
    }
    case Pattern::Checker: {
      auto ix = int32_t(std::floor(p.x * inv)), iy = int32_t(std::floor(p.y * inv)), iz = int32_t(std::floor(p.z * inv));
      bool odd = ((ix + iy + iz) & 1) != 0;
      float j = 0.9f + 0.2f * cell_hash(ix, iy, iz, s.seed);
      out.albedo = (odd ? s.color_a : s.color_b) * j;
      out.roughness = odd ? s.roughness : s.roughness_b;
      break;
    }
    case Pattern::Marble: {
      float n = fbm(p * 2.0f * inv, 5, s.seed);
      float vein = std::pow(std::fabs(std::sin((p.x + p.y + p.z) * 3.0f * inv + 12.0f * n)), 0.25f);
      out.albedo = mix(s.color_b, s.color_a, vein);
      out.roughness = lerp(s.roughness_b, s.roughness, vein);
      break;
    }
  }
  out.albedo = clamp_albedo(out.albedo);
  out.roughness = std::clamp(out.roughness, 0.02f, 1.0f);
  out.metallic = clamp01(out.metallic);
  return out;
}

}  // namespace iif::synth
