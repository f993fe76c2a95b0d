// Procedural, high-frequency albedo / roughness patterns computed from a 3D surface point
// (solid textures in the sense of Perlin 1985): no UVs are needed, so the same material
// function serves the path tracer, the ground-truth G-buffer pass and any later re-render.
//
// Planar patterns (tiles, stripes, planks, prints) project the point onto the two world axes
// perpendicular to the dominant axis of the surface normal, so that every face of a box gets
// an undistorted copy of the pattern.
#pragma once
#include <cstdint>

#include "core/math.h"

namespace iif::synth {

// Smooth value noise in [0, 1] on the integer lattice (quintic fade), and its fractal sum.
float value_noise(const Vec3f& p, uint32_t seed);
float fbm(const Vec3f& p, int octaves, uint32_t seed);  // in [0, 1], mean ~0.5
// Deterministic hash of an integer lattice cell into [0, 1).
float cell_hash(int32_t x, int32_t y, int32_t z, uint32_t seed);

enum class Pattern : uint8_t {
  Solid,    // colour_a with a faint fbm variation (painted plaster)
  Tiles,    // square tiles of period `scale`, per-tile colour between a and b, grout colour c
  Stripes,  // wallpaper stripes of period `scale`: a / b bands with thin c pin-lines
  Planks,   // wood floor / furniture: planks with per-plank tone, ring grain from fbm
  Wood,     // 3D ring wood grain around the local vertical axis
  Print,    // textile / poster print: per-cell dots and diamonds in a/b/c on a background
  Checker,  // checkerboard of period `scale` with a slight per-cell jitter
  Marble,   // veined fbm between a and b
};
const char* to_string(Pattern p);

struct PatternSpec {
  Pattern type = Pattern::Solid;
  Vec3f color_a{0.6f}, color_b{0.3f}, color_c{0.1f};
  float scale = 0.2f;       // pattern period in metres
  float roughness = 0.5f;   // base roughness
  float roughness_b = 0.5f; // roughness of the secondary feature (grout, stripes, dark grain)
  float metallic = 0.0f;
  Vec3f origin{0.0f};       // shifts the pattern so that two objects never line up
  uint32_t seed = 0;
};

struct PatternSample {
  Vec3f albedo;
  float roughness = 0.5f;
  float metallic = 0.0f;
};

// Material at a surface point with unit normal n (any orientation).
PatternSample eval_pattern(const PatternSpec& spec, const Vec3f& position, const Vec3f& normal);

}  // namespace iif::synth
