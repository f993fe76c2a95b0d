// The neural material field of docs/method.md §5.1: scene cube normalisation -> hash grid -> MLP ->
// sigmoid heads, as one object shared by the trainer (which owns and updates it) and the
// MaterialField that later stages query (ngp_field.h).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "iif/serialize.h"
#include "learn/hash_grid.h"
#include "learn/laplace.h"
#include "learn/mlp.h"

namespace iif {

// The scalar bounding cube of docs/method.md §5.1: [lo, hi]^3 with lo/hi the min/max over all
// coordinates of all hit points, padded by 1% of the extent on each side.
struct SceneCube {
  float lo = 0.0f, hi = 1.0f;
  static SceneCube from_bounds(float min_coord, float max_coord, float pad = 0.01f);
  Vec3f normalise(const Vec3f& p) const {
    const float s = 1.0f / (hi - lo);
    return {(p.x - lo) * s, (p.y - lo) * s, (p.z - lo) * s};
  }
};

class NgpModel {
 public:
  static constexpr int kBlock = 64;  // rays per MLP block

  NgpModel() = default;
  NgpModel(const HashGridConfig& grid, const SceneCube& cube, uint64_t seed);

  HashGrid grid;
  Mlp mlp;
  SceneCube cube;

  // World-space points -> predicted Laplace per point. Parallel (TBB) over blocks; thread-safe.
  void predict(const Vec3f* points, size_t n, PredictedLaplace* out) const;

  void serialize(Writer& w) const;
  static NgpModel deserialize(Reader& r);
};

}  // namespace iif
