#include "ipt/surface_light_field.h"

#include "ipt/brackets.h"
#include "ipt/transport_cache.h"  // half conversion

#include <Imath/half.h>

#include <algorithm>
#include <numeric>
#include <stdexcept>


namespace iif::ipt {

Vec3f ldr_radiance(const Vec3f& c, float exposure, const MonotoneCrf& crf) {
  const float e = exposure > 0 ? exposure : 1.0f;
  return Vec3f(crf.inverse(0, c.x), crf.inverse(1, c.y), crf.inverse(2, c.z)) / e;
}

Vec3f observed_radiance(const Scene& scene, const View& view, int x, int y, const MonotoneCrf& crf) {
  const Vec3f c = rgb_at(view.image, x, y);
  return scene.ldr ? ldr_radiance(c, view.exposure, crf) : c;
}

uint8_t clipped_channels(const Vec3f& ldr) {
  uint8_t m = 0;
  for (int c = 0; c < 3; ++c)
    if (ldr[c] >= kSaturatedPixel) m |= uint8_t(1u << c);
  return m;
}

std::shared_ptr<SurfaceLightField> SurfaceLightField::from_points(const std::vector<Vec3f>& points,
                                                 const std::vector<Vec3f>& radiance, int resolution,
                                                 Vec3f cube_min, float cube_size,
                                                 const std::vector<uint8_t>* clipped, SlfBuildStats* stats) {
  if (resolution < 1 || resolution > 1024) throw std::invalid_argument("SurfaceLightField: resolution in [1, 1024]");
  if (points.size() != radiance.size()) throw std::invalid_argument("SurfaceLightField: points/radiance sizes differ");
  if (clipped && clipped->size() != points.size())
    throw std::invalid_argument("SurfaceLightField: points/clipped sizes differ");
  auto fp = std::make_shared<SurfaceLightField>();
  SurfaceLightField& f = *fp;
  f.res_ = resolution;
  f.lo_ = cube_min;
  f.size_ = cube_size > 0 ? cube_size : 1.0f;
  std::vector<std::pair<uint32_t, uint32_t>> kp;  // key, point index
  kp.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    int64_t k = f.key_of(points[i]);
    if (k >= 0 && is_finite(radiance[i])) kp.emplace_back(uint32_t(k), uint32_t(i));
  }
  SlfBuildStats st;
  std::sort(kp.begin(), kp.end());  // (key, index): fixed summation order, deterministic
  for (size_t i = 0; i < kp.size();) {
    size_t j = i;
    double sum[3] = {0, 0, 0};
    int64_t n[3] = {0, 0, 0};
    float clipped_max[3] = {0, 0, 0};
    for (; j < kp.size() && kp[j].first == kp[i].first; ++j) {
      const uint32_t p = kp[j].second;
      const uint8_t mask = clipped ? (*clipped)[p] : 0;
      for (int c = 0; c < 3; ++c) {
        const float r = radiance[p][c];
        if (mask & (1u << c)) {
          clipped_max[c] = std::max(clipped_max[c], r);
          ++st.clipped_readings;
        } else {
          sum[c] += r;
          ++n[c];
        }
      }
    }
    Vec3f v;
    for (int c = 0; c < 3; ++c) {
      if (n[c]) {
        v[c] = float(sum[c] / double(n[c]));
      } else {
        v[c] = clipped_max[c];
        ++st.clipped_only_channels;
      }
    }
    st.channels += 3;
    f.keys_.push_back(kp[i].first);
    f.values_.push_back(v);
    i = j;
  }
  st.readings = 3 * kp.size();
  if (stats) *stats = st;
  f.build_table();
  return fp;
}

std::shared_ptr<SurfaceLightField> SurfaceLightField::build(const Scene& scene, const GBuffers& gb, const MonotoneCrf& crf,
                                           int resolution, SlfBuildStats* stats) {
  if (gb.views.size() != scene.views.size())
    throw std::invalid_argument("SurfaceLightField: GBuffers has " + std::to_string(gb.views.size()) +
                                " views, the scene " + std::to_string(scene.views.size()));
  std::vector<Vec3f> pts, rad;
  std::vector<uint8_t> clipped;
  Vec3f lo(1e30f), hi(-1e30f);
  const std::vector<uint8_t> normal = normal_views(scene);  // brackets read the lights, not the surfaces
  for (size_t v = 0; v < scene.views.size(); ++v) {
    const auto& g = gb.views[v];
    const auto& view = scene.views[v];
    if (view.image.width != g.width || view.image.height != g.height)
      throw std::invalid_argument("SurfaceLightField: view " + view.name + " image and G-buffer sizes differ");
    if (!view_on(&normal, v)) continue;
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        const GSample& s = g.at(x, y);
        if (!s.valid()) continue;
        pts.push_back(s.position);
        rad.push_back(observed_radiance(scene, view, x, y, crf));
        clipped.push_back(scene.ldr ? clipped_channels(rgb_at(view.image, x, y)) : 0);
        lo = vmin(lo, s.position);
        hi = vmax(hi, s.position);
      }
  }
  if (pts.empty()) return from_points({}, {}, resolution, Vec3f(0), 1, nullptr, stats);
  float size = max_component(hi - lo);
  float pad = 0.01f * std::max(size, 1e-6f);
  return from_points(pts, rad, resolution, lo - Vec3f(pad), size + 2 * pad, &clipped, stats);
}

namespace {

bool holds(const std::vector<uint32_t>& sorted, int64_t key) {
  return key >= 0 && std::binary_search(sorted.begin(), sorted.end(), uint32_t(key));
}

// The fallback ring of `keys` (sorted, with their values) on an r^3 grid: every 26-neighbour
// that `taken` does not hold gets the mean of its neighbours among `keys`, appended in sorted key
// order (deterministic). `taken` must hold `keys` themselves.
template <class Taken>
void append_fallback_ring(const std::vector<uint32_t>& keys, const std::vector<Vec3f>& values, int64_t r,
                          Taken&& taken, std::vector<uint32_t>& out_keys, std::vector<Vec3f>& out_values) {
  std::vector<uint32_t> cand;
  for (uint32_t k : keys) {
    int64_t ix = k / (r * r), iy = (k / r) % r, iz = k % r;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          int64_t x = ix + dx, y = iy + dy, z = iz + dz;
          if (x < 0 || y < 0 || z < 0 || x >= r || y >= r || z >= r) continue;
          int64_t nk = (x * r + y) * r + z;
          if (!taken(nk)) cand.push_back(uint32_t(nk));
        }
  }
  std::sort(cand.begin(), cand.end());
  cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
  for (uint32_t k : cand) {
    int64_t ix = k / (r * r), iy = (k / r) % r, iz = k % r;
    Vec3f sum(0);
    int n = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          int64_t x = ix + dx, y = iy + dy, z = iz + dz;
          if (x < 0 || y < 0 || z < 0 || x >= r || y >= r || z >= r) continue;
          auto it = std::lower_bound(keys.begin(), keys.end(), uint32_t((x * r + y) * r + z));
          if (it != keys.end() && *it == uint32_t((x * r + y) * r + z)) {
            sum += values[size_t(it - keys.begin())];
            ++n;
          }
        }
    out_keys.push_back(k);
    out_values.push_back(n ? sum / float(n) : Vec3f(0));
  }
}

}  // namespace

void SurfaceLightField::build_table() {
  auto insert_all = [&](size_t count) {
    size_t cap = 16;
    while (cap < count + count / 2) cap <<= 1;
    table_.assign(cap, Slot{});
    for (size_t i = 0; i < count; ++i) {
      size_t slot = hash_key(all_keys_[i]) & (cap - 1);
      while (table_[slot].key_plus_1) slot = (slot + 1) & (cap - 1);
      table_[slot].key_plus_1 = all_keys_[i] + 1;
      for (int c = 0; c < 3; ++c) table_[slot].rgb[c] = half_to_float(float_to_half(all_values_[i][c]));
    }
  };
  const int64_t r = res_;
  // Observed voxels, then their fallback ring (what lookup() falls back to next to a reading).
  all_keys_ = keys_;
  all_values_ = values_;
  append_fallback_ring(keys_, values_, r, [&](int64_t k) { return holds(keys_, k); }, all_keys_, all_values_);
  if (!completed_keys_.empty()) {
    // Completed voxels and their own ring, where the observed ones left the grid empty.
    std::vector<uint32_t> observed_ring(all_keys_.begin() + ptrdiff_t(keys_.size()), all_keys_.end());
    all_keys_.insert(all_keys_.end(), completed_keys_.begin(), completed_keys_.end());
    all_values_.insert(all_values_.end(), completed_values_.begin(), completed_values_.end());
    append_fallback_ring(completed_keys_, completed_values_, r,
                         [&](int64_t k) { return holds(keys_, k) || holds(observed_ring, k) || holds(completed_keys_, k); },
                         all_keys_, all_values_);
  }
  insert_all(all_keys_.size());
  mask_ = uint32_t(table_.size() - 1);
  all_keys_ = {};
  all_values_ = {};
}

std::shared_ptr<SurfaceLightField> SurfaceLightField::completed(std::vector<uint32_t> keys,
                                                                std::vector<Vec3f> values) const {
  if (keys.size() != values.size()) throw std::invalid_argument("SurfaceLightField::completed: keys/values sizes differ");
  if (!std::is_sorted(keys.begin(), keys.end()) || std::adjacent_find(keys.begin(), keys.end()) != keys.end())
    throw std::invalid_argument("SurfaceLightField::completed: keys must be sorted and unique");
  const uint64_t cells = uint64_t(res_) * uint64_t(res_) * uint64_t(res_);
  for (uint32_t k : keys)
    if (k >= cells || find(k) >= 0)
      throw std::invalid_argument("SurfaceLightField::completed: voxel " + std::to_string(k) +
                                  " is outside the grid or already answered");
  auto f = std::make_shared<SurfaceLightField>();
  f->res_ = res_;
  f->lo_ = lo_;
  f->size_ = size_;
  f->keys_ = keys_;
  f->values_ = values_;
  f->completed_keys_ = std::move(keys);
  f->completed_values_ = std::move(values);
  f->build_table();
  return f;
}

int64_t SurfaceLightField::find_occupied(int64_t key) const {
  // Sorted keys: a binary search (build time and occupied() only).
  if (key < 0) return -1;
  auto it = std::lower_bound(keys_.begin(), keys_.end(), uint32_t(key));
  return it != keys_.end() && *it == uint32_t(key) ? int64_t(it - keys_.begin()) : -1;
}

int64_t SurfaceLightField::find(int64_t key) const {  // slot, -1 when absent
  if (key < 0 || table_.empty()) return -1;
  const size_t mask = table_.size() - 1;
  size_t slot = hash_key(uint32_t(key)) & mask;
  const uint32_t want = uint32_t(key) + 1;
  while (uint32_t k = table_[slot].key_plus_1) {
    if (k == want) return int64_t(slot);
    slot = (slot + 1) & mask;
  }
  return -1;
}

Vec3f SurfaceLightField::lookup(const Vec3f& p) const {
  bool seen;
  return lookup(p, seen);
}

Vec3f SurfaceLightField::lookup(const Vec3f& p, bool& seen) const {
  int64_t i = find(key_of(p));
  seen = i >= 0;
  if (!seen) return Vec3f(0);
  const Slot& e = table_[size_t(i)];
  return {e.rgb[0], e.rgb[1], e.rgb[2]};
}

void SurfaceLightField::lookup_many(const Vec3f* p, size_t n, Vec3f* out) const {
  if (table_.empty()) {
    for (size_t i = 0; i < n; ++i) out[i] = Vec3f(0);
    return;
  }
  const size_t mask = table_.size() - 1;
  constexpr size_t kChunk = 32;
  int64_t key[kChunk];
  for (size_t base = 0; base < n; base += kChunk) {
    const size_t m = std::min(kChunk, n - base);
    for (size_t i = 0; i < m; ++i) {
      key[i] = key_of(p[base + i]);
      if (key[i] >= 0) __builtin_prefetch(&table_[hash_key(uint32_t(key[i])) & mask]);
    }
    for (size_t i = 0; i < m; ++i) {
      Vec3f& o = out[base + i];
      o = Vec3f(0);
      if (key[i] < 0) continue;
      size_t slot = hash_key(uint32_t(key[i])) & mask;
      const uint32_t want = uint32_t(key[i]) + 1;
      while (uint32_t k = table_[slot].key_plus_1) {
        if (k == want) {
          const Slot& e = table_[slot];
          o = Vec3f(e.rgb[0], e.rgb[1], e.rgb[2]);
          break;
        }
        slot = (slot + 1) & mask;
      }
    }
  }
}

void SurfaceLightField::serialize(Writer& w) const {
  w.pod<int32_t>(res_);
  w.pod(lo_);
  w.pod(size_);
  w.vec(keys_);
  w.vec(values_);
  w.vec(completed_keys_);
  w.vec(completed_values_);
}

std::shared_ptr<const SurfaceLightField> SurfaceLightField::deserialize(Reader& r) {
  auto f = std::make_shared<SurfaceLightField>();
  f->res_ = r.pod<int32_t>();
  f->lo_ = r.pod<Vec3f>();
  f->size_ = r.pod<float>();
  f->keys_ = r.vec<uint32_t>();
  f->values_ = r.vec<Vec3f>();
  f->completed_keys_ = r.vec<uint32_t>();
  f->completed_values_ = r.vec<Vec3f>();
  if (f->res_ < 1 || f->res_ > 1024 || f->keys_.size() != f->values_.size() || !(f->size_ > 0) ||
      f->completed_keys_.size() != f->completed_values_.size())
    throw FormatError("SurfaceLightField: inconsistent serialised data");
  if (!std::is_sorted(f->keys_.begin(), f->keys_.end()) ||
      !std::is_sorted(f->completed_keys_.begin(), f->completed_keys_.end()))
    throw FormatError("SurfaceLightField: keys not sorted");
  f->build_table();
  return f;
}

}  // namespace iif::ipt
