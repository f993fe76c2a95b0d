#include "ipt/shading_points.h"

namespace iif::ipt {

std::vector<MaterialSample> query_materials(const GBuffers& gb, const PixelSelection& sel, const MaterialField& field) {
  std::vector<MaterialSample> out(sel.pixels.size());
  size_t begin = 0;
  while (begin < sel.pixels.size()) {
    size_t end = begin;
    const uint32_t v = sel.pixels[begin].view;
    while (end < sel.pixels.size() && sel.pixels[end].view == v) ++end;
    std::vector<Vec3f> pts;
    std::vector<int32_t> obj;
    for (size_t i = begin; i < end; ++i) {
      const GSample& s = gb.views[v].at(sel.pixels[i].x, sel.pixels[i].y);
      pts.push_back(s.position);
      obj.push_back(s.object);
    }
    field.query(int(v), pts.data(), obj.data(), pts.size(), out.data() + begin);
    begin = end;
  }
  return out;
}

std::vector<ShadingPoint> make_shading_points(const Scene& scene, const GBuffers& gb, const PixelSelection& sel,
                                              const MaterialField* field) {
  std::vector<MaterialSample> mats;
  if (field) mats = query_materials(gb, sel, *field);
  std::vector<ShadingPoint> pts(sel.pixels.size());
  for (size_t i = 0; i < sel.pixels.size(); ++i) {
    const TrainingPixel& tp = sel.pixels[i];
    const GSample& s = gb.views[tp.view].at(tp.x, tp.y);
    const View& view = scene.views[tp.view];
    ShadingPoint& p = pts[i];
    p.position = s.position;
    p.normal = s.normal;
    p.wo = normalize(view.camera.c2w.translation() - s.position);
    p.prim = s.prim;
    p.observed = rgb_at(view.image, tp.x, tp.y);
    p.exposure = view.exposure > 0 ? view.exposure : 1.0f;
    if (field) p.brdf = BrdfParams{mats[i].albedo, mats[i].roughness, mats[i].metallic};
  }
  return pts;
}

std::vector<CachePoint> make_cache_points(const Scene& scene, const GBuffers& gb, const PixelSelection& sel) {
  std::vector<CachePoint> pts(sel.pixels.size());
  for (size_t i = 0; i < sel.pixels.size(); ++i) {
    const TrainingPixel& tp = sel.pixels[i];
    const GSample& s = gb.views[tp.view].at(tp.x, tp.y);
    pts[i].position = s.position;
    pts[i].normal = s.normal;
    pts[i].wo = normalize(scene.views[tp.view].camera.c2w.translation() - s.position);
    pts[i].prim = s.prim;
  }
  return pts;
}

}  // namespace iif::ipt
