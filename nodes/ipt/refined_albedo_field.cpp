#include "ipt/refined_albedo_field.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

namespace iif::ipt {

bool CellGrid::key(int32_t object, const Vec3f& p, uint64_t& out) const {
  constexpr int64_t kMax = int64_t(1) << kAxisBits;
  if (object < 0 || object >= kMax) return false;
  uint64_t k = uint64_t(object);
  for (int a = 0; a < 3; ++a) {
    const float f = std::floor((p[a] - origin[a]) / cell_size);
    if (!(f >= 0 && f < float(kMax))) return false;  // also rejects NaN
    k = (k << kAxisBits) | uint64_t(f);
  }
  out = k;
  return true;
}

RefinedAlbedoField::RefinedAlbedoField(std::shared_ptr<const MaterialField> base, CellGrid grid,
                                       std::vector<uint64_t> cells, std::vector<Vec3f> delta)
    : PointwiseTransformField(std::move(base), "RefinedAlbedoField"), grid_(grid), cells_(std::move(cells)),
      delta_(std::move(delta)) {
  if (cells_.size() != delta_.size()) throw std::invalid_argument("RefinedAlbedoField: cells and corrections differ in count");
  if (!(grid_.cell_size > 0)) throw std::invalid_argument("RefinedAlbedoField: cell size must be > 0");
  for (size_t i = 1; i < cells_.size(); ++i)
    if (cells_[i] <= cells_[i - 1]) throw std::invalid_argument("RefinedAlbedoField: cells not sorted and unique");
}

Vec3f RefinedAlbedoField::correction(int32_t object, const Vec3f& p) const {
  uint64_t k;
  if (!grid_.key(object, p, k)) return Vec3f(0);
  auto it = std::lower_bound(cells_.begin(), cells_.end(), k);
  if (it == cells_.end() || *it != k) return Vec3f(0);
  return delta_[size_t(it - cells_.begin())];
}

void RefinedAlbedoField::apply(const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* inout) const {
  if (!objects || cells_.empty()) return;
  for (size_t i = 0; i < n; ++i) {
    const Vec3f d = correction(objects[i], points[i]);
    if (d.x == 0 && d.y == 0 && d.z == 0) continue;
    for (int c = 0; c < 3; ++c) inout[i].albedo[c] = std::clamp(inout[i].albedo[c] + d[c], 0.0f, 1.0f);
  }
}

void RefinedAlbedoField::serialize(Writer& w) const {
  w.str(kind());
  base().serialize(w);
  w.pod(grid_.origin);
  w.pod(grid_.cell_size);
  w.vec(cells_);
  w.vec(delta_);
}

std::shared_ptr<const MaterialField> RefinedAlbedoField::load(Reader& r) {
  auto base = MaterialField::deserialize(r);
  CellGrid g;
  g.origin = r.pod<Vec3f>();
  g.cell_size = r.pod<float>();
  auto cells = r.vec<uint64_t>();
  auto delta = r.vec<Vec3f>();
  try {
    return std::make_shared<RefinedAlbedoField>(std::move(base), g, std::move(cells), std::move(delta));
  } catch (const std::invalid_argument& e) {
    throw FormatError(std::string("albedo_refined: ") + e.what());
  }
}

void register_albedo_refined_kind() {
  static std::once_flag once;
  std::call_once(once, [] { MaterialField::register_kind("albedo_refined", &RefinedAlbedoField::load); });
}

namespace {
// Also at static-initialisation time, so a cached entry loads before any refine node ran.
[[maybe_unused]] const bool registered = (register_albedo_refined_kind(), true);
}  // namespace

}  // namespace iif::ipt
