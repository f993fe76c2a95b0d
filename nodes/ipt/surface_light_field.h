// Surface light field (METHOD §5): a sparse voxel grid over the scene cube; each occupied voxel
// holds the mean observed linear radiance of the pixel-centre hits inside it. It stands in for
// indirect light: a secondary ray that hits a non-emitter returns the SLF value there.
//
// Storage: sorted voxel keys (x * R + y) * R + z with their mean RGB (what is serialised), plus
// an open-addressing hash table over the keys rebuilt on load, so a lookup is one hash probe
// chain (the transport cache does ~10^8 of them).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "core/math.h"
#include "iif/value.h"
#include "ipt/camera_response.h"
#include "ipt/huge_page_allocator.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif::ipt {

// Linear radiance of a view's pixel: HDR as is, LDR = inverse CRF(pixel) / exposure.
Vec3f observed_radiance(const Scene& scene, const View& view, int x, int y, const MonotoneCrf& crf);

class SurfaceLightField final : public TypedValue<SurfaceLightField> {
 public:
  static constexpr const char* kTypeName = "SurfaceLightField";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "sparse voxel grid of mean observed linear radiance (indirect light)";

  SurfaceLightField() = default;
  // Cube = scalar min/max of all hit points, padded by 1% (the METHOD §4 cube).
  static std::shared_ptr<SurfaceLightField> build(const Scene& scene, const GBuffers& gbuffers, const MonotoneCrf& crf,
                                 int resolution = 256);
  // From explicit points and radiance (tests, custom sources).
  static std::shared_ptr<SurfaceLightField> from_points(const std::vector<Vec3f>& points, const std::vector<Vec3f>& radiance,
                                       int resolution, Vec3f cube_min, float cube_size);

  // Mean radiance of the voxel holding p; an empty voxel falls back to the mean of its occupied
  // 26 neighbours, else 0 (surfaces never seen by any view).
  Vec3f lookup(const Vec3f& p) const;
  // lookup() of n points at once (out[i] = lookup(p[i]), bit for bit): the table slots of a
  // chunk of points are computed and prefetched before any is probed, so that their cache
  // misses overlap (the transport cache's hot loop; added for it).
  void lookup_many(const Vec3f* p, size_t n, Vec3f* out) const;
  bool occupied(const Vec3f& p) const { return find_occupied(key_of(p)) >= 0; }

  int resolution() const { return res_; }
  size_t voxels() const { return keys_.size(); }
  Vec3f cube_min() const { return lo_; }
  float cube_size() const { return size_; }

  void serialize(Writer& w) const override;
  static std::shared_ptr<const SurfaceLightField> deserialize(Reader& r);

 private:
  int64_t key_of(const Vec3f& p) const;  // -1 outside the cube
  int64_t find(int64_t key) const;       // index into values_, -1 when empty
  int64_t find_occupied(int64_t key) const;  // index into values_, only occupied voxels
  void build_table();
  int res_ = 256;
  Vec3f lo_;
  float size_ = 1;
  std::vector<uint32_t> keys_;  // sorted
  std::vector<Vec3f> values_;
  // Derived on build/load, not serialised: the empty neighbours of occupied voxels with their
  // neighbour means (the fallback, precomputed so that a lookup is a single probe chain).
  std::vector<uint32_t> all_keys_;
  std::vector<Vec3f> all_values_;
  // Open addressing, power-of-two size; each slot holds its key + 1 (0 = empty) and the value
  // in half floats, so that a lookup touches one cache line (it is the hot loop of the cache).
  struct Slot {
    uint32_t key_plus_1 = 0;
    uint16_t rgb[3] = {0, 0, 0};
    uint16_t index_hi = 0;  // unused padding
  };
  std::vector<Slot, HugePageAllocator<Slot>> table_;  // huge pages: a lookup is one miss, no page walk
  std::vector<uint32_t> slot_index_;  // slot -> index into all_ (build time only)
};

}  // namespace iif::ipt
