#include "fusion/material_render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/image_io.h"

namespace iif {

MaterialMaps render_material_maps(const MaterialField& field, const GBuffers& gbuffers) {
  MaterialMaps out;
  for (size_t v = 0; v < gbuffers.views.size(); ++v) {
    const GBuffer& g = gbuffers.views[v];
    out.views.push_back(ViewMaps::zeros(g.width, g.height));
    ViewMaps& m = out.views.back();
    const int spp = std::max(g.spp, 1);
    const float inv = 1.0f / float(spp);
    tbb::parallel_for(tbb::blocked_range<int>(0, g.height), [&](const tbb::blocked_range<int>& rows) {
      std::vector<Vec3f> points;
      std::vector<int32_t> objects;
      std::vector<size_t> where;  // sample slot -> pixel x
      std::vector<MaterialSample> res;
      for (int y = rows.begin(); y < rows.end(); ++y) {
        points.clear(), objects.clear(), where.clear();
        for (int x = 0; x < g.width; ++x)
          for (int s = 0; s < spp; ++s) {
            const GSample& smp = g.at(x, y, s);
            if (!smp.valid()) continue;
            points.push_back(smp.position);
            objects.push_back(smp.object);
            where.push_back(size_t(x));
          }
        res.resize(points.size());
        if (!points.empty()) field.query(int(v), points.data(), objects.data(), points.size(), res.data());
        for (size_t i = 0; i < res.size(); ++i) {  // fixed order: deterministic sums
          const int x = int(where[i]);
          const MaterialSample& r = res[i];
          for (int c = 0; c < 3; ++c) {
            m.albedo.at(x, y, c) += r.albedo[c] * inv;
            m.albedo_scale.at(x, y, c) += r.albedo_scale[c] * inv;
          }
          m.roughness.at(x, y) += r.roughness * inv;
          m.metallic.at(x, y) += r.metallic * inv;
          m.roughness_scale.at(x, y) += r.roughness_scale * inv;
          m.metallic_scale.at(x, y) += r.metallic_scale * inv;
        }
      }
    });
  }
  return out;
}

std::vector<FileSet::File> material_map_files(const MaterialMaps& maps, const std::vector<std::string>& names,
                                              bool with_scales, const std::string& prefix) {
  std::vector<FileSet::File> files;
  for (size_t v = 0; v < maps.views.size(); ++v) {
    const std::string name = v < names.size() && !names[v].empty() ? names[v] : std::to_string(v);
    const ViewMaps& m = maps.views[v];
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
  }
  return files;
}

}  // namespace iif
