// Multiresolution hash encoding (Instant-NGP, Müller et al. 2022) as docs/method.md §5.1 configures
// it: L levels of F = 2 features, a table of 2^log2_table entries per level, base resolution 16,
// per-level scale 1.3, trilinear interpolation, spatial hash  x·1 ⊕ y·2654435761 ⊕ z·805459861
// mod T, and dense indexing for the coarse levels whose vertex grid fits in the table.
//
// Level l has scale s_l = base · b^l; a point x ∈ [0,1]^3 sits in cell floor(x·s_l) and its 8
// vertices have integer coordinates in [0, floor(s_l) + 1], so a dense level stores
// (floor(s_l) + 2)^3 entries. Parameters of all levels live in one float array (level offsets),
// which is what the optimiser sees.
//
// The gradient w.r.t. the table is sparse. backward_level() scatters one level for a whole batch:
// running the levels as independent tasks gives a deterministic, atomics-free reduction without
// per-thread copies of the table (see docs/fusion-training.md).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/math.h"

namespace iif {

struct HashGridConfig {
  int levels = 32;
  int log2_table = 19;
  int base_resolution = 16;
  float per_level_scale = 1.3f;
  static constexpr int kFeatures = 2;  // F, fixed: the kernels are written for pairs
  int output_dim() const { return levels * kFeatures; }
};

class HashGrid {
 public:
  struct Level {
    float scale = 0;         // s_l
    uint32_t resolution = 0; // vertices per axis
    uint32_t entries = 0;    // table entries of this level
    bool dense = false;
    size_t offset = 0;       // first float of this level in params()
  };

  HashGrid() = default;
  HashGrid(const HashGridConfig& config, uint64_t seed);  // table ~ U(-1e-4, 1e-4)

  // Number of floats a grid of this configuration stores, without allocating it (throws
  // std::invalid_argument for an invalid configuration).
  static size_t count_params(const HashGridConfig& config);

  const HashGridConfig& config() const { return config_; }
  const std::vector<Level>& levels() const { return levels_; }
  int output_dim() const { return config_.output_dim(); }
  size_t num_params() const { return params_.size(); }
  std::vector<float>& params() { return params_; }
  const std::vector<float>& params() const { return params_; }

  // The 8 vertex entries (index into the level, not into params) and trilinear weights of x.
  // x is clamped into [0,1]^3 (non-finite coordinates become 0).
  static void corners(const Level& level, uint32_t table_mask, Vec3f x, uint32_t idx[8], float w[8]);

  // out[i * output_dim() + 2l + f] = feature f of level l at x[i]; x normalised into [0,1]^3.
  void encode(const Vec3f* x, size_t n, float* out) const;

  // grad[level offset + 2·entry + f] += Σ_i w_i · dout[i][2l + f] for one level, points in order.
  // When touched != nullptr, also sets one bit per updated float (for the lazy optimiser).
  void backward_level(int level, const Vec3f* x, size_t n, const float* dout, float* grad,
                      uint64_t* touched = nullptr) const;
  // All levels, one TBB task per level (deterministic: each level's sum runs in point order).
  void backward(const Vec3f* x, size_t n, const float* dout, float* grad, uint64_t* touched = nullptr) const;

  uint32_t table_mask() const { return (1u << config_.log2_table) - 1u; }

 private:
  HashGridConfig config_;
  std::vector<Level> levels_;
  std::vector<float> params_;
};

}  // namespace iif
