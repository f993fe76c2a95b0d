#include "learn/hash_grid.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/rng.h"
#include "learn/multiversion.h"

namespace iif {

namespace {
void validate(const HashGridConfig& config) {
  if (config.levels < 1 || config.levels > 64) throw std::invalid_argument("hash grid: levels must be in [1, 64]");
  if (config.log2_table < 4 || config.log2_table > 26)
    throw std::invalid_argument("hash grid: log2_table must be in [4, 26]");
  if (config.base_resolution < 1) throw std::invalid_argument("hash grid: base_resolution must be >= 1");
  if (!(config.per_level_scale >= 1.0f) || !(config.per_level_scale <= 16.0f))
    throw std::invalid_argument("hash grid: per_level_scale must be in [1, 16]");
}

std::vector<HashGrid::Level> make_levels(const HashGridConfig& config, size_t& total) {
  validate(config);
  const uint64_t table = uint64_t(1) << config.log2_table;
  std::vector<HashGrid::Level> levels;
  size_t offset = 0;
  for (int l = 0; l < config.levels; ++l) {
    HashGrid::Level lv;
    const double scale = config.base_resolution * std::pow(double(config.per_level_scale), double(l));
    lv.scale = float(std::min(scale, 1e9));
    const uint64_t res = uint64_t(std::floor(lv.scale)) + 2;
    lv.resolution = uint32_t(std::min<uint64_t>(res, 0xffffffffu));
    const bool fits = res < (1u << 21) && res * res * res <= table;
    lv.dense = fits;
    lv.entries = uint32_t(fits ? res * res * res : table);
    lv.offset = offset;
    // Levels start on 64-float boundaries so that per-level tasks never share a word of the lazy
    // optimiser's touched bitmap (one bit per float).
    offset += (size_t(lv.entries) * HashGridConfig::kFeatures + 63) / 64 * 64;
    levels.push_back(lv);
  }
  total = offset;
  return levels;
}
}  // namespace

size_t HashGrid::count_params(const HashGridConfig& config) {
  size_t total = 0;
  make_levels(config, total);
  return total;
}

HashGrid::HashGrid(const HashGridConfig& config, uint64_t seed) : config_(config) {
  size_t offset = 0;
  levels_ = make_levels(config, offset);
  params_.resize(offset);
  Pcg32 rng(seed, 0x6861736867726964ull);  // "hashgrid"
  for (float& p : params_) p = (rng.uniform() * 2.0f - 1.0f) * 1e-4f;
}

namespace {
[[gnu::always_inline]] inline void corners_impl(const HashGrid::Level& level, uint32_t table_mask, Vec3f x,
                                              uint32_t idx[8], float w[8]) {
  float pos[3], frac[3];
  uint32_t cell[3];
  for (int a = 0; a < 3; ++a) {
    float v = x[a];
    v = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;  // also maps NaN to 0
    pos[a] = v * level.scale;
    const float fl = std::floor(pos[a]);
    cell[a] = uint32_t(fl);
    frac[a] = pos[a] - fl;
  }
  for (int c = 0; c < 8; ++c) {
    const uint32_t dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const uint32_t X = cell[0] + dx, Y = cell[1] + dy, Z = cell[2] + dz;
    w[c] = (dx ? frac[0] : 1.0f - frac[0]) * (dy ? frac[1] : 1.0f - frac[1]) * (dz ? frac[2] : 1.0f - frac[2]);
    if (level.dense)
      idx[c] = X + level.resolution * (Y + level.resolution * Z);
    else
      idx[c] = (X * 1u ^ Y * 2654435761u ^ Z * 805459861u) & table_mask;
  }
}
}  // namespace

void HashGrid::corners(const Level& level, uint32_t table_mask, Vec3f x, uint32_t idx[8], float w[8]) {
  corners_impl(level, table_mask, x, idx, w);
}

// Fine levels are gathered and scattered at effectively random table entries (the spatial hash
// spreads neighbouring vertices over the table), so both kernels wait on cache misses. They
// compute the corners of points a little ahead of the one they gather / scatter and prefetch
// those entries, so that many misses are in flight at once; the arithmetic is unchanged (same
// expressions, same order), so the results are bit-identical to the one-point-at-a-time loops.
// Measured at the demo set's grid (L 16, 2^19, 16 384 Morton-sorted points): encode 1.5x,
// backward 1.8x faster (docs/benchmarks.md).
namespace {
constexpr size_t kEncodeChunk = 64;  // points whose corners are computed before their gathers
constexpr size_t kScatterAhead = 16; // points between computing corners and scattering them
}  // namespace

IIF_MULTIVERSION void HashGrid::encode(const Vec3f* x, size_t n, float* out) const {
  const int dim = output_dim();
  const uint32_t mask = table_mask();
  uint32_t idx[kEncodeChunk][8];
  float w[kEncodeChunk][8];
  for (size_t b0 = 0; b0 < n; b0 += kEncodeChunk) {
    const size_t B = std::min(kEncodeChunk, n - b0);
    for (int l = 0; l < config_.levels; ++l) {
      const Level& lv = levels_[l];
      const float* table = params_.data() + lv.offset;
      for (size_t i = 0; i < B; ++i) {
        corners_impl(lv, mask, x[b0 + i], idx[i], w[i]);
        for (int c = 0; c < 8; ++c) __builtin_prefetch(table + 2 * size_t(idx[i][c]));
      }
      for (size_t i = 0; i < B; ++i) {
        float f0 = 0, f1 = 0;
        for (int c = 0; c < 8; ++c) {
          f0 += w[i][c] * table[2 * size_t(idx[i][c])];
          f1 += w[i][c] * table[2 * size_t(idx[i][c]) + 1];
        }
        out[(b0 + i) * dim + 2 * l] = f0;
        out[(b0 + i) * dim + 2 * l + 1] = f1;
      }
    }
  }
}

IIF_MULTIVERSION void HashGrid::backward_level(int level, const Vec3f* x, size_t n, const float* dout, float* grad,
                              uint64_t* touched) const {
  const int dim = output_dim();
  const uint32_t mask = table_mask();
  const Level& lv = levels_[level];
  float* g = grad + lv.offset;
  // Ring of the corners of points [i, i + kScatterAhead): point j's sit in slot j % kScatterAhead.
  uint32_t idx[kScatterAhead][8];
  float w[kScatterAhead][8];
  const auto prepare = [&](size_t j) {
    uint32_t* id = idx[j % kScatterAhead];
    corners_impl(lv, mask, x[j], id, w[j % kScatterAhead]);
    for (int c = 0; c < 8; ++c) __builtin_prefetch(g + 2 * size_t(id[c]), 1);
  };
  for (size_t j = 0; j < std::min(kScatterAhead, n); ++j) prepare(j);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t* id = idx[i % kScatterAhead];
    const float* wi = w[i % kScatterAhead];
    const float d0 = dout[i * dim + 2 * level], d1 = dout[i * dim + 2 * level + 1];
    if (!(d0 == 0.0f && d1 == 0.0f)) {  // else a masked ray
      for (int c = 0; c < 8; ++c) {
        g[2 * size_t(id[c])] += wi[c] * d0;
        g[2 * size_t(id[c]) + 1] += wi[c] * d1;
      }
      if (touched)
        for (int c = 0; c < 8; ++c) {
          const size_t f = lv.offset + 2 * size_t(id[c]);
          touched[f >> 6] |= uint64_t(3) << (f & 63);  // f even: both features share the word
        }
    }
    if (i + kScatterAhead < n) prepare(i + kScatterAhead);
  }
}

void HashGrid::backward(const Vec3f* x, size_t n, const float* dout, float* grad, uint64_t* touched) const {
  // Fine levels cost the most (cache misses): hand them out first.
  tbb::parallel_for(
      tbb::blocked_range<int>(0, config_.levels, 1),
      [&](const tbb::blocked_range<int>& r) {
        for (int j = r.begin(); j < r.end(); ++j) backward_level(config_.levels - 1 - j, x, n, dout, grad, touched);
      },
      tbb::simple_partitioner());
}

}  // namespace iif
