#include "learn/ngp_model.h"

#include <tbb/parallel_for.h>

#include <cmath>

namespace iif {

SceneCube SceneCube::from_bounds(float min_coord, float max_coord, float pad) {
  if (!(std::isfinite(min_coord) && std::isfinite(max_coord)) || !(max_coord >= min_coord)) return {0.0f, 1.0f};
  float extent = max_coord - min_coord;
  if (!(extent > 0.0f)) extent = std::max(1e-3f, std::fabs(min_coord) * 1e-3f);  // a single point
  return {min_coord - pad * extent, max_coord + pad * extent};
}

NgpModel::NgpModel(const HashGridConfig& g, const SceneCube& c, uint64_t seed)
    : grid(g, seed), mlp(g.output_dim(), seed + 1), cube(c) {}

void NgpModel::predict(const Vec3f* points, size_t n, PredictedLaplace* out) const {
  const size_t blocks = (n + kBlock - 1) / kBlock;
  const int dim = grid.output_dim();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, blocks, 4), [&](const tbb::blocked_range<size_t>& r) {
    std::vector<float> x(size_t(kBlock) * dim), h1(kBlock * Mlp::kHidden), h2(kBlock * Mlp::kHidden),
        o(kBlock * Mlp::kOut);
    Vec3f xn[kBlock];
    for (size_t blk = r.begin(); blk < r.end(); ++blk) {
      const size_t b0 = blk * kBlock;
      const int B = int(std::min<size_t>(kBlock, n - b0));
      for (int i = 0; i < B; ++i) xn[i] = cube.normalise(points[b0 + i]);
      grid.encode(xn, B, x.data());
      mlp.forward(x.data(), B, h1.data(), h2.data(), o.data());
      for (int i = 0; i < B; ++i) predict_heads(o.data() + size_t(i) * Mlp::kOut, out[b0 + i]);
    }
  });
}

void NgpModel::serialize(Writer& w) const {
  const auto& c = grid.config();
  w.pod<int32_t>(c.levels);
  w.pod<int32_t>(c.log2_table);
  w.pod<int32_t>(c.base_resolution);
  w.pod<float>(c.per_level_scale);
  w.pod<float>(cube.lo);
  w.pod<float>(cube.hi);
  w.vec(grid.params());
  w.vec(mlp.params());
}

NgpModel NgpModel::deserialize(Reader& r) {
  HashGridConfig c;
  c.levels = r.pod<int32_t>();
  c.log2_table = r.pod<int32_t>();
  c.base_resolution = r.pod<int32_t>();
  c.per_level_scale = r.pod<float>();
  SceneCube cube;
  cube.lo = r.pod<float>();
  cube.hi = r.pod<float>();
  // Read the arrays first (bounded by the buffer), check them against the configuration, and
  // only then allocate the model: a corrupt header cannot trigger a huge allocation.
  auto gp = r.vec<float>();
  auto mp = r.vec<float>();
  size_t expected = 0;
  try {
    expected = HashGrid::count_params(c);
  } catch (const std::exception& e) {
    throw FormatError(std::string("NGP field: bad grid configuration: ") + e.what());
  }
  const size_t mlp_expected = size_t(c.output_dim()) * Mlp::kHidden + size_t(Mlp::kHidden) * (Mlp::kHidden + Mlp::kOut);
  if (gp.size() != expected || mp.size() != mlp_expected)
    throw FormatError("NGP field: parameter count does not match the grid configuration");
  NgpModel m(c, cube, 0);
  m.grid.params() = std::move(gp);
  m.mlp.params() = std::move(mp);
  m.mlp.refresh_transposes();
  return m;
}

}  // namespace iif
