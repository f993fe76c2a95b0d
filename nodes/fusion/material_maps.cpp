#include "fusion/material_maps.h"

#include <algorithm>

#include "core/image_serialize.h"
#include "iif/registry.h"

namespace iif {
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
      serialize_image(w, *im);
}

std::shared_ptr<const MaterialMaps> MaterialMaps::deserialize(Reader& r) {
  auto m = std::make_shared<MaterialMaps>();
  auto n = r.pod<uint64_t>();
  if (n > r.remaining()) throw FormatError("MaterialMaps: view count exceeds data");
  m->views.resize(n);
  for (auto& v : m->views)
    for (Image* im : {&v.albedo, &v.roughness, &v.metallic, &v.albedo_scale, &v.roughness_scale, &v.metallic_scale})
      *im = deserialize_image(r, "MaterialMaps");
  return m;
}

IIF_REGISTER_TYPE(MaterialMaps);

}  // namespace iif
