// Where a path's random numbers come from (docs/rendering.md, "Samplers").
//
// A path draws its numbers dimension by dimension in a fixed order: the sub-pixel position
// (2D), then per bounce the emitter pick (1D), the point on the emitter (2D), the BRDF direction
// (2D), the lobe choice (1D) and Russian roulette (1D). Two streams give them:
//  - RandomStream: independent PCG32 numbers. The synthetic datasets are rendered with it, so it
//    keeps the exact sequence the renderer always drew.
//  - SobolStream: within one pixel, the spp samples of every dimension pair (of the first ten
//    draws; the deeper ones are PCG32) are the points of an Owen-scrambled Sobol (0,2)-sequence,
//    and each pair gets its own scramble and its own random order of the samples ("padding",
//    Kollig & Keller 2002), so pairs do not correlate. Owen scrambling is a randomisation:
//    every single number is still uniform on [0, 1), so every sample is unbiased and two streams
//    with different seeds are independent — but within a pixel the points are stratified, which
//    lowers the noise of the smooth part of the integrand (the pixel footprint, the direct
//    light). The scramble is the hash-based nested
//    uniform scramble of Burley (2020), "Practical Hash-based Owen Scrambling": a bijection on
//    32-bit integers in which output bit k depends only on input bits at or below k (in reversed
//    bit order: the digits above it), which is what Owen scrambling requires.
// With spp a power of two, a pixel's samples are a whole (0, m, 2)-net in every pair.
#pragma once
#include <cstdint>

#include "core/math.h"
#include "core/rng.h"

namespace iif {

class PathSampleStream {
 public:
  virtual ~PathSampleStream() = default;
  virtual float next1d() = 0;
  virtual Vec2f next2d() = 0;
};

class RandomStream final : public PathSampleStream {
 public:
  explicit RandomStream(Pcg32& rng) : rng_(rng) {}
  float next1d() override { return rng_.uniform(); }
  Vec2f next2d() override {
    const float u = rng_.uniform();  // two statements: u before v, the order the renderer always drew
    const float v = rng_.uniform();
    return {u, v};
  }

 private:
  Pcg32& rng_;
};

namespace sobol {

inline uint32_t reverse_bits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  return (x >> 16) | (x << 16);
}

// A random bijection of 32-bit integers where bit k of the result depends only on bits <= k of x
// (Laine & Karras 2011, Burley 2020's constants): multiplying by an odd number, adding, and
// x ^= x * even all carry information only upward.
inline uint32_t laine_karras(uint32_t x, uint32_t seed) {
  x ^= x * 0x3d20adeau;
  x += seed;
  x *= (seed >> 16) | 1u;
  x ^= x * 0x05526c56u;
  x ^= x * 0x53a22864u;
  return x;
}

// Owen scrambling of a 32-bit binary fraction (bit 31 = the first digit after the point): each
// digit is flipped by a random function of the digits before it.
inline uint32_t owen_scramble(uint32_t x, uint32_t seed) { return reverse_bits(laine_karras(reverse_bits(x), seed)); }

// The first two Sobol dimensions as 32-bit fractions: the van der Corput sequence, and the
// sequence of generator columns v_0 = 2^31, v_k = v_{k-1} ^ (v_{k-1} >> 1).
inline uint32_t dimension0(uint32_t index) { return reverse_bits(index); }
inline uint32_t dimension1(uint32_t index) {
  uint32_t x = 0;
  for (uint32_t v = 0x80000000u; index; index >>= 1, v ^= v >> 1)
    if (index & 1u) x ^= v;
  return x;
}

inline float to_unit(uint32_t x) { return float(x >> 8) * 0x1p-24f; }  // [0, 1), never 1

}  // namespace sobol

class SobolStream final : public PathSampleStream {
 public:
  // The first kSobolDraws draws of a sample (the sub-pixel position and the first two bounces'
  // light and BRDF samples: where stratification lowers the noise) are Sobol; the deeper ones,
  // whose integrands are too high-dimensional to gain from it, are independent PCG32 numbers from
  // a stream of (pixel, sample) — cheaper, and just as unbiased.
  static constexpr uint32_t kSobolDraws = 10;
  explicit SobolStream(uint64_t pixel_seed) : seed_(pixel_seed) {}
  // Sample `index` (0-based within the pixel) starts at the first dimension.
  void start(uint32_t index) {
    index_ = index;
    dimension_ = 0;
    deep_.reseed(seed_, index);
  }
  float next1d() override {
    if (dimension_ >= kSobolDraws) return deep_.uniform();
    const uint32_t s = dimension_seed(), shuffled = sobol::owen_scramble(index_, s);
    return sobol::to_unit(sobol::owen_scramble(sobol::dimension0(shuffled), lowbias32(s ^ 0x1d1du)));
  }
  Vec2f next2d() override {
    if (dimension_ >= kSobolDraws) {
      const float u = deep_.uniform();
      const float v = deep_.uniform();
      return {u, v};
    }
    const uint32_t s = dimension_seed(), shuffled = sobol::owen_scramble(index_, s);
    return {sobol::to_unit(sobol::owen_scramble(sobol::dimension0(shuffled), lowbias32(s ^ 0x2d2du))),
            sobol::to_unit(sobol::owen_scramble(sobol::dimension1(shuffled), lowbias32(s ^ 0x3d3du)))};
  }

 private:
  uint32_t dimension_seed() { return uint32_t(mix_seed(seed_, dimension_++)); }
  uint64_t seed_;
  uint32_t index_ = 0, dimension_ = 0;
  Pcg32 deep_;
};

}  // namespace iif
