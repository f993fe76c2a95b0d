// PCG32 (O'Neill 2014): small, fast, and deterministic across platforms, so that a fixed seed
// gives the same renders and the same training on every machine. Streams let each pixel /
// tile / worker draw independent sequences without shared state.
#pragma once
#include <cstdint>

namespace iif {

class Pcg32 {
 public:
  Pcg32(uint64_t seed = 0, uint64_t stream = 0) { reseed(seed, stream); }
  void reseed(uint64_t seed, uint64_t stream) {
    state_ = 0;
    inc_ = (stream << 1u) | 1u;
    next_u32();
    state_ += seed;
    next_u32();
  }
  uint32_t next_u32() {
    uint64_t old = state_;
    state_ = old * 6364136223846793005ull + inc_;
    auto xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    auto rot = static_cast<uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
  }
  // Uniform in [0, 1): 24 random mantissa bits, never returns 1.
  float uniform() { return static_cast<float>(next_u32() >> 8) * 0x1p-24f; }
  // Uniform integer in [0, n) without modulo bias worth caring about (n << 2^32).
  uint32_t below(uint32_t n) { return static_cast<uint32_t>((static_cast<uint64_t>(next_u32()) * n) >> 32); }
  // Standard normal via Box-Muller.
  float normal();

 private:
  uint64_t state_ = 0, inc_ = 1;
};

// Stateless hash of several integers into a seed (SplitMix64 finaliser chain).
constexpr uint64_t mix_seed(uint64_t a, uint64_t b = 0, uint64_t c = 0) {
  auto f = [](uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  return f(f(f(a) ^ b) ^ c);
}

// Stateless 32-bit integer hash (Wellons' lowbias32): lattice-cell colours, hash-table slots.
constexpr uint32_t lowbias32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

}  // namespace iif
