#include "fusion/material_maps.h"

#include <algorithm>

#include "iif/registry.h"

namespace iif {
namespace {

void put(Writer& w, const Image& im) {
  w.pod<int32_t>(im.width);
  w.pod<int32_t>(im.height);
  w.pod<int32_t>(im.channels);
  w.vec(im.data);
}
Image get(Reader& r) {
  Image im;
  im.width = r.pod<int32_t>();
  im.height = r.pod<int32_t>();
  im.channels = r.pod<int32_t>();
  im.data = r.vec<float>();
  if (im.width < 0 || im.height < 0 || im.channels < 0 ||
      im.data.size() != size_t(im.width) * size_t(im.height) * size_t(im.channels))
    throw FormatError("MaterialMaps: image size does not match its extents");
  return im;
}

}  // namespace

ViewMaps ViewMaps::zeros(int w, int h) {
  ViewMaps m;
  m.albedo = Image(w, h, 3);
  m.roughness = Image(w, h, 1);
  m.metallic = Image(w, h, 1);
  m.albedo_scale = Image(w, h, 3);
  m.roughness_scale = Image(w, h, 1);
  m.metallic_scale = Image(w, h, 1);
  return m;
}

void MaterialMaps::serialize(Writer& w) const {
  w.pod<uint64_t>(views.size());
  for (const auto& v : views)
    for (const Image* im : {&v.albedo, &v.roughness, &v.metallic, &v.albedo_scale, &v.roughness_scale,
                            &v.metallic_scale})
      put(w, *im);
}

std::shared_ptr<const MaterialMaps> MaterialMaps::deserialize(Reader& r) {
  auto m = std::make_shared<MaterialMaps>();
  auto n = r.pod<uint64_t>();
  if (n > r.remaining()) throw FormatError("MaterialMaps: view count exceeds data");
  m->views.resize(n);
  for (auto& v : m->views)
    for (Image* im : {&v.albedo, &v.roughness, &v.metallic, &v.albedo_scale, &v.roughness_scale, &v.metallic_scale})
      *im = get(r);
  return m;
}

IIF_REGISTER_TYPE(MaterialMaps);

}  // namespace iif
