#include "scene/scene.h"

#include "core/image_serialize.h"
#include "iif/registry.h"

namespace iif {
void Scene::serialize(Writer& w) const {
  w.vec(mesh.positions);
  w.vec(mesh.triangles);
  w.vec(mesh.object_id);
  w.pod<uint64_t>(mesh.object_names.size());
  for (const auto& n : mesh.object_names) w.str(n);
  w.pod<uint8_t>(ldr ? 1 : 0);
  for (const auto& c : truth_crf.curve) w.vec(c);
  w.pod<uint64_t>(views.size());
  for (const auto& v : views) {
    w.str(v.name);
    w.pod(v.camera);
    serialize_image(w, v.image);
    w.pod(v.exposure);
    w.vec(v.object_index);
    serialize_image(w, v.truth.albedo);
    serialize_image(w, v.truth.roughness);
    serialize_image(w, v.truth.metallic);
    serialize_image(w, v.truth.emission);
  }
}

std::shared_ptr<const Scene> Scene::deserialize(Reader& r) {
  auto s = std::make_shared<Scene>();
  s->mesh.positions = r.vec<Vec3f>();
  s->mesh.triangles = r.vec<std::array<uint32_t, 3>>();
  s->mesh.object_id = r.vec<int32_t>();
  auto n = r.pod<uint64_t>();
  if (n > r.remaining()) throw FormatError("Scene: object count exceeds data");
  for (uint64_t i = 0; i < n; ++i) s->mesh.object_names.push_back(r.str());
  s->ldr = r.pod<uint8_t>() != 0;
  for (auto& c : s->truth_crf.curve) c = r.vec<float>();
  auto nv = r.pod<uint64_t>();
  if (nv > r.remaining()) throw FormatError("Scene: view count exceeds data");
  s->views.resize(nv);
  for (auto& v : s->views) {
    v.name = r.str();
    v.camera = r.pod<Camera>();
    v.image = deserialize_image(r, "Scene");
    v.exposure = r.pod<float>();
    v.object_index = r.vec<int32_t>();
    v.truth.albedo = deserialize_image(r, "Scene");
    v.truth.roughness = deserialize_image(r, "Scene");
    v.truth.metallic = deserialize_image(r, "Scene");
    v.truth.emission = deserialize_image(r, "Scene");
  }
  return s;
}

IIF_REGISTER_TYPE(Scene);

}  // namespace iif
