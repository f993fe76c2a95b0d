// Surface light field (docs/method.md §6.1): a sparse voxel grid over the scene cube; each occupied
// voxel holds the mean observed linear radiance of the pixel-centre hits inside it. It stands in
// for indirect light: a secondary ray that hits a non-emitter returns the SLF value there.
//
// Saturated LDR channels are lower bounds, not readings: averaged in, they made the lit walls
// around a lamp too dim (indirect light biased low near every light). Per voxel and channel the
// mean is over the unclipped readings (another view at a lower exposure often has one); a channel
// with none keeps the largest lower bound (the tightest).
//
// Storage: sorted voxel keys (x * R + y) * R + z with their mean RGB (what is serialised), plus
// an open-addressing hash table over the keys rebuilt on load, so a lookup is one hash probe
// chain (the transport cache does ~10^8 of them).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "core/math.h"
#include "core/rng.h"
#include "iif/value.h"
#include "ipt/camera_response.h"
#include "ipt/huge_page_allocator.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif::ipt {

// Linear radiance of an LDR pixel value read at `exposure` (<= 0: 1): inverse CRF(pixel) / exposure.
Vec3f ldr_radiance(const Vec3f& pixel, float exposure, const MonotoneCrf& crf);
// Linear radiance of a view's pixel: HDR as is, LDR as ldr_radiance.
Vec3f observed_radiance(const Scene& scene, const View& view, int x, int y, const MonotoneCrf& crf);
// Bit c set: LDR channel c is saturated (>= kSaturatedPixel), so its radiance is a lower bound.
uint8_t clipped_channels(const Vec3f& ldr);

// What a build saw, per (voxel, channel): readings are pixel channels; a clipped-only channel had
// no unclipped reading and holds the largest of its lower bounds.
struct SlfBuildStats {
  size_t readings = 0, clipped_readings = 0;
  size_t channels = 0, clipped_only_channels = 0;
};

class SurfaceLightField final : public TypedValue<SurfaceLightField> {
 public:
  static constexpr const char* kTypeName = "SurfaceLightField";
  static constexpr uint32_t kTypeVersion = 2;  // v2: completed voxels
  static constexpr const char* kTypeDoc = "sparse voxel grid of mean observed linear radiance (indirect light)";

  SurfaceLightField() = default;
  // From the views that are no bracket (ipt/brackets.h: short frames read the lights, their
  // surfaces a byte or two). Cube = scalar min/max of their hit points, padded by 1% (the
  // docs/method.md §5.1 cube).
  static std::shared_ptr<SurfaceLightField> build(const Scene& scene, const GBuffers& gbuffers, const MonotoneCrf& crf,
                                 int resolution = 256, SlfBuildStats* stats = nullptr);
  // From explicit points and radiance (tests, custom sources); clipped: one clipped_channels()
  // mask per point (none: every reading counts).
  static std::shared_ptr<SurfaceLightField> from_points(const std::vector<Vec3f>& points, const std::vector<Vec3f>& radiance,
                                       int resolution, Vec3f cube_min, float cube_size,
                                       const std::vector<uint8_t>* clipped = nullptr, SlfBuildStats* stats = nullptr);

  // Mean radiance of the voxel holding p; an empty voxel falls back to the mean of its occupied
  // 26 neighbours, else 0 (surfaces never seen by any view).
  Vec3f lookup(const Vec3f& p) const;
  // lookup() that also says whether p's voxel or one of its neighbours was seen (false: the 0 of
  // a surface no view saw, not a reading).
  Vec3f lookup(const Vec3f& p, bool& seen) const;
  // lookup() of n points at once (out[i] = lookup(p[i]), bit for bit): the table slots of a
  // chunk of points are computed and prefetched before any is probed, so that their cache
  // misses overlap (the transport cache's hot loop; added for it).
  void lookup_many(const Vec3f* p, size_t n, Vec3f* out) const;
  // lookup() in two phases, for a caller that has other work to do while the table's cache line
  // arrives: probe() finds p's first table slot and prefetches it; value(probe(p)) == lookup(p),
  // bit for bit. The transport cache probes each hit right after its ray packet and reads the
  // values after the point's last packet, so the misses hide behind Embree's traversal.
  struct Probe {
    uint32_t want = 0;  // key + 1; 0: outside the cube or an empty table (value 0)
    uint32_t slot = 0;  // first slot of the probe chain
  };
  Probe probe(const Vec3f& p) const {
    const int64_t k = key_of(p);
    if (k < 0 || table_.empty()) return {};
    const uint32_t slot = hash_key(uint32_t(k)) & mask_;
    __builtin_prefetch(&table_[slot]);
    return {uint32_t(k) + 1, slot};
  }
  Vec3f value(const Probe& q) const {
    if (!q.want) return Vec3f(0);
    for (uint32_t slot = q.slot;; slot = (slot + 1) & mask_) {
      const Slot& e = table_[slot];
      if (e.key_plus_1 == q.want) return Vec3f(e.rgb[0], e.rgb[1], e.rgb[2]);
      if (!e.key_plus_1) return Vec3f(0);
    }
  }
  bool occupied(const Vec3f& p) const { return find_occupied(key_of(p)) >= 0; }

  // Completion (ipt/slf_completion.h): a copy with voxels no view saw filled in, `keys` (sorted,
  // unique, none already answered by lookup()) with their estimated radiance. Observed voxels and
  // their fallback neighbours keep their values bit for bit; the added voxels get a fallback ring
  // of their own (empty neighbours still unanswered, the mean of their added neighbours).
  std::shared_ptr<SurfaceLightField> completed(std::vector<uint32_t> keys, std::vector<Vec3f> values) const;
  size_t completed_voxels() const { return completed_keys_.size(); }
  // The voxel key of p (x * R + y) * R + z, -1 outside the cube.
  int64_t voxel_key(const Vec3f& p) const { return key_of(p); }
  float voxel_size() const { return size_ / float(res_); }

  int resolution() const { return res_; }
  size_t voxels() const { return keys_.size(); }
  size_t table_bytes() const { return table_.size() * sizeof(Slot); }  // the lookup table (occupied + fallback)
  Vec3f cube_min() const { return lo_; }
  float cube_size() const { return size_; }

  void serialize(Writer& w) const override;
  static std::shared_ptr<const SurfaceLightField> deserialize(Reader& r);

 private:
  int64_t key_of(const Vec3f& p) const {  // -1 outside the cube
    Vec3f q = (p - lo_) * (float(res_) / size_);
    if (!(q.x >= 0 && q.y >= 0 && q.z >= 0)) return -1;
    int64_t ix = int64_t(q.x), iy = int64_t(q.y), iz = int64_t(q.z);
    if (ix >= res_ || iy >= res_ || iz >= res_) return -1;
    return (ix * res_ + iy) * res_ + iz;
  }
  static uint32_t hash_key(uint32_t k) { return lowbias32(k); }
  int64_t find(int64_t key) const;       // index into values_, -1 when empty
  int64_t find_occupied(int64_t key) const;  // index into values_, only occupied voxels
  void build_table();
  int res_ = 256;
  Vec3f lo_;
  float size_ = 1;
  std::vector<uint32_t> keys_;  // sorted
  std::vector<Vec3f> values_;
  std::vector<uint32_t> completed_keys_;  // sorted; disjoint from keys_ and their fallback ring
  std::vector<Vec3f> completed_values_;
  // Derived on build/load, not serialised: the empty neighbours of occupied voxels with their
  // neighbour means (the fallback, precomputed so that a lookup is a single probe chain).
  std::vector<uint32_t> all_keys_;
  std::vector<Vec3f> all_values_;
  // Open addressing, power-of-two size; each slot holds its key + 1 (0 = empty) and the value,
  // rounded to half precision (what the SLF has always returned) but stored as floats: 16-byte
  // aligned slots never straddle a cache line (12-byte half slots did, one in four), and a
  // lookup needs no half-to-float table (Imath's is 256 KiB, three more random reads).
  struct alignas(16) Slot {
    uint32_t key_plus_1 = 0;
    float rgb[3] = {0, 0, 0};
  };
  std::vector<Slot, HugePageAllocator<Slot>> table_;  // huge pages: a lookup is one miss, no page walk
  uint32_t mask_ = 0;                                  // table_.size() - 1
};

}  // namespace iif::ipt
