#include "fusion/material_render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <climits>
#include <stdexcept>

#include "core/image_io.h"
#include "core/rng.h"

namespace iif {

namespace {

// Scratch of one worker: the row's valid samples and the field's answers.
struct RowScratch {
  std::vector<Vec3f> points;
  std::vector<int32_t> objects;
  std::vector<int> where;  // sample slot -> pixel x
  std::vector<MaterialSample> res;
  std::vector<MaterialSample> root;  // the probes' answers of the root field (shade_probes)
};

// Zero maps of one view; with MapScales::Drop the three scale images stay empty.
ViewMaps blank_maps(int width, int height, MapScales scales) {
  if (scales == MapScales::Keep) return ViewMaps::zeros(width, height);
  ViewMaps m;
  m.albedo = Image(width, height, 3);
  m.roughness = Image(width, height, 1);
  m.metallic = Image(width, height, 1);
  return m;
}

// Adds sample i of the row (weight inv) to its pixel of m (and to its scale images if it has them).
void accumulate(const MaterialSample& r, int x, int y, float inv, ViewMaps& m) {
  for (int c = 0; c < 3; ++c) m.albedo.at(x, y, c) += r.albedo[c] * inv;
  m.roughness.at(x, y) += r.roughness * inv;
  m.metallic.at(x, y) += r.metallic * inv;
  if (m.albedo_scale.empty()) return;
  for (int c = 0; c < 3; ++c) m.albedo_scale.at(x, y, c) += r.albedo_scale[c] * inv;
  m.roughness_scale.at(x, y) += r.roughness_scale * inv;
  m.metallic_scale.at(x, y) += r.metallic_scale * inv;
}

// Lists the valid samples of row y's pixels (samples[x * spp + s]) in k, skipping the pixels x
// with skip[x] set (skip may be null), and queries the field there: k.res holds its answers, and
// with `root_too` and a field that transforms another, k.root holds that base's answers (the
// network queried once for both: field.query is the base's query transformed, bit for bit).
void query_row(const MaterialField& field, int view, const GSample* samples, int width, int spp,
               const uint8_t* skip, bool root_too, RowScratch& k) {
  k.points.clear(), k.objects.clear(), k.where.clear(), k.root.clear();
  for (int x = 0; x < width; ++x) {
    if (skip && skip[x]) continue;
    for (int s = 0; s < spp; ++s) {
      const GSample& smp = samples[size_t(x) * spp + s];
      if (!smp.valid()) continue;
      k.points.push_back(smp.position);
      k.objects.push_back(smp.object);
      k.where.push_back(x);
    }
  }
  k.res.resize(k.points.size());
  if (k.points.empty()) return;
  const MaterialField* root = root_too ? field.transform_base() : nullptr;
  if (!root) {
    field.query(view, k.points.data(), k.objects.data(), k.points.size(), k.res.data());
    return;
  }
  root->query(view, k.points.data(), k.objects.data(), k.points.size(), k.res.data());
  k.root.assign(k.res.begin(), k.res.end());
  field.transform_samples(k.points.data(), k.objects.data(), k.res.size(), k.res.data());
}

// Adds the mean of the field over each pixel's spp samples of row y (samples[x * spp + s]),
// skipping the pixels x with skip[x] set (skip may be null). With `base` (the maps of
// field.transform_base()) both are filled from one query: the same sums in the same order as
// two renders from these samples, so both are bit for bit theirs.
void shade_row(const MaterialField& field, int view, const GSample* samples, int width, int spp, int y,
               ViewMaps& m, ViewMaps* base, RowScratch& k, const uint8_t* skip = nullptr) {
  query_row(field, view, samples, width, spp, skip, base != nullptr, k);
  const float inv = 1.0f / float(spp);
  if (base)
    for (size_t i = 0; i < k.root.size(); ++i) accumulate(k.root[i], k.where[i], y, inv, *base);  // fixed order
  for (size_t i = 0; i < k.res.size(); ++i) accumulate(k.res[i], k.where[i], y, inv, m);  // fixed order: deterministic sums
}

// What one pixel's probes saw: their common object id (-1: all missed), or kMixed.
constexpr int32_t kMixed = INT32_MIN;
int32_t probe_object(const GSample* probes, int n) {
  const int32_t first = probes[0].valid() ? probes[0].object : -1;
  for (int s = 1; s < n; ++s)
    if ((probes[s].valid() ? probes[s].object : -1) != first) return kMixed;
  return first;
}

// 1 where a pixel needs the full samples: its probes saw more than one object (or hits and
// misses), or a 4-neighbour's probes saw another object than its own, so a boundary runs
// through or beside it (a sliver between two probes of this pixel shows in the neighbour's).
PixelMask boundary_pixels(const std::vector<GSample>& probes, int width, int height, int n) {
  std::vector<int32_t> seen(size_t(width) * height);
  for (size_t p = 0; p < seen.size(); ++p) seen[p] = probe_object(&probes[p * n], n);
  PixelMask mask(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const int32_t o = seen[size_t(y) * width + x];
      bool edge = o == kMixed;
      if (x > 0) edge |= seen[size_t(y) * width + x - 1] != o;
      if (x + 1 < width) edge |= seen[size_t(y) * width + x + 1] != o;
      if (y > 0) edge |= seen[size_t(y - 1) * width + x] != o;
      if (y + 1 < height) edge |= seen[size_t(y + 1) * width + x] != o;
      mask.on[size_t(y) * width + x] = edge;
    }
  return mask;
}

// The largest difference between two of the samples [i0, i1) (i1 > i0) in any channel.
float spread(const MaterialSample* r, size_t i0, size_t i1) {
  auto channels = [&](size_t i, float v[5]) {
    v[0] = r[i].albedo[0], v[1] = r[i].albedo[1], v[2] = r[i].albedo[2], v[3] = r[i].roughness, v[4] = r[i].metallic;
  };
  float lo[5], hi[5], v[5];
  channels(i0, lo);
  channels(i0, hi);
  for (size_t i = i0 + 1; i < i1; ++i) {
    channels(i, v);
    for (int c = 0; c < 5; ++c) lo[c] = std::min(lo[c], v[c]), hi[c] = std::max(hi[c], v[c]);
  }
  float d = 0;
  for (int c = 0; c < 5; ++c) d = std::max(d, hi[c] - lo[c]);
  return d;
}

// The probe stage of row y: queries the field at the probes of the pixels that `full` (the row's
// boundary mask) leaves, and adds a pixel's probe mean to the maps when its probes agree within
// `tolerance` in every channel; the other pixels are marked in `full`. The agreement is judged on
// the root field's answers (the transform's base, or the field itself), so a transformed field
// and its base mark the same pixels and the one-pass render stays that of two renders.
void shade_probes(const MaterialField& field, int view, const GSample* probes, int width, int n, int y,
                  float tolerance, ViewMaps& m, ViewMaps* base, RowScratch& k, uint8_t* full) {
  query_row(field, view, probes, width, n, full, /*root_too=*/true, k);
  const MaterialSample* judged = k.root.empty() ? k.res.data() : k.root.data();
  const float inv = 1.0f / float(n);
  for (size_t i0 = 0; i0 < k.res.size();) {  // one pixel's probes at a time
    size_t i1 = i0 + 1;
    while (i1 < k.res.size() && k.where[i1] == k.where[i0]) ++i1;
    const int x = k.where[i0];
    if (spread(judged, i0, i1) > tolerance) {
      full[x] = 1;
    } else {
      for (size_t i = i0; i < i1; ++i) {
        if (base) accumulate(k.root[i], x, y, inv, *base);
        accumulate(k.res[i], x, y, inv, m);
      }
    }
    i0 = i1;
  }
}

// One view with adaptive sampling: probes everywhere, the full samples where the probes disagree
// or a boundary is near. A full pixel's samples are exactly those of trace_view_rows (same seed,
// same packets), so it equals the non-adaptive render; elsewhere the pixel is its probes' mean.
size_t shade_view_adaptive(const MaterialField& field, const Camera& cam, const RayScene& rays,
                           const SubpixelSampling& sampling, int probe_spp, float tolerance, size_t v, ViewMaps& m,
                           ViewMaps* b) {
  const int W = cam.width, H = cam.height;
  const SubpixelSampling probe = probe_sampling(sampling, probe_spp);
  std::vector<GSample> probes(size_t(W) * H * probe_spp);
  trace_view_rows(rays, cam, probe, v, [&](int y, const GSample* row) {
    std::copy(row, row + size_t(W) * probe_spp, &probes[size_t(y) * W * probe_spp]);
  });
  PixelMask full = boundary_pixels(probes, W, H, probe_spp);
  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
    FtzDazScope ftz;
    RowScratch k;
    std::vector<GSample> row(size_t(W) * sampling.spp);
    std::vector<uint8_t> others(W);
    for (int y = rows.begin(); y < rows.end(); ++y) {
      uint8_t* on = &full.on[size_t(y) * W];
      shade_probes(field, int(v), &probes[size_t(y) * W * probe_spp], W, probe_spp, y, tolerance, m, b, k, on);
      if (!trace_view_row_masked(rays, cam, sampling, v, y, on, row.data())) continue;
      for (int x = 0; x < W; ++x) others[x] = !on[x];
      shade_row(field, int(v), row.data(), W, sampling.spp, y, m, b, k, others.data());
    }
  });
  return full.pixels();
}

}  // namespace

SubpixelSampling probe_sampling(const SubpixelSampling& sampling, int probe_spp) {
  SubpixelSampling probe = sampling;
  probe.spp = probe_spp;
  probe.seed = mix_seed(sampling.seed, 0x70726f6265ull);  // "probe": independent of the full samples' stream
  return probe;
}

MaterialMaps render_material_maps(const MaterialField& field, const Scene& scene, const RayScene& rays,
                                  const SubpixelSampling& sampling, MaterialMaps* base_maps,
                                  const MapRenderOptions& options, MapRenderCounts* counts) {
  if (base_maps && !field.transform_base())
    throw std::invalid_argument("render_material_maps: base maps asked of a field that transforms no other");
  const bool adaptive = options.probe_spp > 0 && options.probe_spp < sampling.spp;
  MaterialMaps out;
  if (base_maps) base_maps->views.clear();
  MapRenderCounts n;
  for (size_t v = 0; v < scene.views.size(); ++v) {
    const Camera& cam = scene.views[v].camera;
    out.views.push_back(blank_maps(cam.width, cam.height, options.scales));
    ViewMaps& m = out.views.back();
    ViewMaps* b = nullptr;
    if (base_maps) b = &base_maps->views.emplace_back(blank_maps(cam.width, cam.height, options.scales));
    const size_t pixels = size_t(cam.width) * cam.height;
    n.pixels += pixels;
    if (adaptive) {
      n.full_pixels += shade_view_adaptive(field, cam, rays, sampling, options.probe_spp, options.probe_tolerance, v, m, b);
      continue;
    }
    n.full_pixels += pixels;
    trace_view_rows(rays, cam, sampling, v, [&](int y, const GSample* row) {
      RowScratch k;
      shade_row(field, int(v), row, cam.width, sampling.spp, y, m, b, k);
    });
  }
  if (counts) *counts = n;
  return out;
}

MaterialMaps render_material_maps(const MaterialField& field, const GBuffers& gbuffers) {
  MaterialMaps out;
  for (size_t v = 0; v < gbuffers.views.size(); ++v) {
    const GBuffer& g = gbuffers.views[v];
    out.views.push_back(ViewMaps::zeros(g.width, g.height));
    ViewMaps& m = out.views.back();
    const int spp = std::max(g.spp, 1);
    tbb::parallel_for(tbb::blocked_range<int>(0, g.height), [&](const tbb::blocked_range<int>& rows) {
      RowScratch k;
      for (int y = rows.begin(); y < rows.end(); ++y)
        shade_row(field, int(v), &g.at(0, y, 0), g.width, spp, y, m, nullptr, k);
    });
  }
  return out;
}

std::vector<FileSet::File> material_map_files(const MaterialMaps& maps, const std::vector<std::string>& names,
                                              bool with_scales, const std::string& prefix) {
  // Views encoded in parallel (an image's encoding is serial), joined in view order.
  std::vector<std::vector<FileSet::File>> per_view(maps.views.size());
  tbb::parallel_for(size_t(0), maps.views.size(), [&](size_t v) {
    const std::string name = v < names.size() && !names[v].empty() ? names[v] : std::to_string(v);
    const ViewMaps& m = maps.views[v];
    std::vector<FileSet::File>& files = per_view[v];
    auto add = [&](const std::string& modality, const Image& im, bool png) {
      if (im.empty()) return;
      files.push_back({prefix + modality + "/" + name + ".exr", encode_exr(im)});
      if (png) files.push_back({prefix + modality + "/" + name + ".png", encode_png(im)});
    };
    add("albedo", m.albedo, true);
    add("roughness", m.roughness, true);
    add("metallic", m.metallic, true);
    if (with_scales) {
      add("albedo_scale", m.albedo_scale, false);
      add("roughness_scale", m.roughness_scale, false);
      add("metallic_scale", m.metallic_scale, false);
    }
  });
  std::vector<FileSet::File> files;
  for (auto& view : per_view)
    for (auto& f : view) files.push_back(std::move(f));
  return files;
}

}  // namespace iif
