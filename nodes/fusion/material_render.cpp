#include "fusion/material_render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <stdexcept>

#include "core/image_io.h"

namespace iif {

namespace {

// Scratch of one worker: the row's valid samples and the field's answers.
struct RowScratch {
  std::vector<Vec3f> points;
  std::vector<int32_t> objects;
  std::vector<int> where;  // sample slot -> pixel x
  std::vector<MaterialSample> res;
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

// Adds the mean of the field over each pixel's spp samples of row y (samples[x * spp + s]). With
// `base` (the maps of field.transform_base()), the base is queried once and both are filled:
// the same sums in the same order as two renders from these samples, so both are bit for bit theirs.
void shade_row(const MaterialField& field, int view, const GSample* samples, int width, int spp, int y,
               ViewMaps& m, ViewMaps* base, RowScratch& k) {
  k.points.clear(), k.objects.clear(), k.where.clear();
  for (int x = 0; x < width; ++x)
    for (int s = 0; s < spp; ++s) {
      const GSample& smp = samples[size_t(x) * spp + s];
      if (!smp.valid()) continue;
      k.points.push_back(smp.position);
      k.objects.push_back(smp.object);
      k.where.push_back(x);
    }
  k.res.resize(k.points.size());
  if (k.points.empty()) return;
  const float inv = 1.0f / float(spp);
  if (base) {
    field.transform_base()->query(view, k.points.data(), k.objects.data(), k.points.size(), k.res.data());
    for (size_t i = 0; i < k.res.size(); ++i) accumulate(k.res[i], k.where[i], y, inv, *base);  // fixed order
    field.transform_samples(k.points.data(), k.objects.data(), k.res.size(), k.res.data());
  } else {
    field.query(view, k.points.data(), k.objects.data(), k.points.size(), k.res.data());
  }
  for (size_t i = 0; i < k.res.size(); ++i) accumulate(k.res[i], k.where[i], y, inv, m);  // fixed order: deterministic sums
}

}  // namespace

MaterialMaps render_material_maps(const MaterialField& field, const Scene& scene, const RayScene& rays,
                                  const SubpixelSampling& sampling, MaterialMaps* base_maps, MapScales scales) {
  if (base_maps && !field.transform_base())
    throw std::invalid_argument("render_material_maps: base maps asked of a field that transforms no other");
  MaterialMaps out;
  if (base_maps) base_maps->views.clear();
  for (size_t v = 0; v < scene.views.size(); ++v) {
    const Camera& cam = scene.views[v].camera;
    out.views.push_back(blank_maps(cam.width, cam.height, scales));
    ViewMaps& m = out.views.back();
    ViewMaps* b = nullptr;
    if (base_maps) b = &base_maps->views.emplace_back(blank_maps(cam.width, cam.height, scales));
    trace_view_rows(rays, cam, sampling, v, [&](int y, const GSample* row) {
      RowScratch k;
      shade_row(field, int(v), row, cam.width, sampling.spp, y, m, b, k);
    });
  }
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
