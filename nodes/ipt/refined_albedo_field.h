// MaterialField kind "albedo_refined": the input field (typically the parameter fit's
// per_object_fit) with a per-cell additive albedo correction (ipt/albedo_refine.h):
//   albedo(p) = clamp(base_albedo(p) + delta[cell(object, p)], 0, 1)
// Roughness, metallic and the scale heads pass through. Cells are the voxels of a regular grid
// over the scene, kept apart per object (two objects that touch never share a correction); a
// query whose cell holds no correction, or whose object is unknown, returns the base unchanged.
//
// Why a grid of surface cells and not the export atlas: MaterialField::query receives points and
// object ids, not triangles, and every consumer (maps, re-render bake, glTF export, relighting)
// reaches the field through that interface; a cell key is computable from exactly that, while an
// atlas texel needs the triangle and its barycentrics.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "fusion/material_field.h"

namespace iif::ipt {

struct CellGrid {
  Vec3f origin{0};
  float cell_size = 1;
  static constexpr int kAxisBits = 16;  // cells per axis < 65536; objects < 65536
  // Packs (object, ix, iy, iz); false when the point or the object is outside the grid's range.
  bool key(int32_t object, const Vec3f& p, uint64_t& out) const;
  static int32_t object_of(uint64_t key) { return int32_t(key >> (3 * kAxisBits)); }
};

class RefinedAlbedoField final : public PointwiseTransformField {
 public:
  // cells sorted and unique, delta beside them.
  RefinedAlbedoField(std::shared_ptr<const MaterialField> base, CellGrid grid, std::vector<uint64_t> cells,
                     std::vector<Vec3f> delta);
  std::string kind() const override { return "albedo_refined"; }
  void serialize(Writer& w) const override;
  static std::shared_ptr<const MaterialField> load(Reader& r);  // after the kind tag

  const CellGrid& grid() const { return grid_; }
  size_t cells() const { return cells_.size(); }
  // The correction at a point (0 where none).
  Vec3f correction(int32_t object, const Vec3f& p) const;

 private:
  void apply(const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* inout) const override;
  CellGrid grid_;
  std::vector<uint64_t> cells_;
  std::vector<Vec3f> delta_;
};

void register_albedo_refined_kind();  // idempotent

}  // namespace iif::ipt
