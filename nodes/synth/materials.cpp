#include "synth/materials.h"

#include <stdexcept>
#include <string>

namespace iif::synth {

ProceduralMaterials::ProceduralMaterials(const Mesh& mesh, std::vector<PatternSpec> per_object)
    : specs_(std::move(per_object)) {
  if (specs_.size() != mesh.num_objects())
    throw std::invalid_argument("ProceduralMaterials: " + std::to_string(specs_.size()) + " materials for " +
                                std::to_string(mesh.num_objects()) + " objects");
  face_normal_.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    const Vec3f& a = mesh.positions[t[0]];
    face_normal_.push_back(normalize(cross(mesh.positions[t[1]] - a, mesh.positions[t[2]] - a)));
  }
}

PatternSample ProceduralMaterials::sample(const Vec3f& position, uint32_t prim, int32_t object) const {
  if (object < 0 || size_t(object) >= specs_.size()) return {Vec3f(0.0f), 1.0f, 0.0f};
  Vec3f n = prim < face_normal_.size() ? face_normal_[prim] : Vec3f(0, 0, 1);
  return eval_pattern(specs_[size_t(object)], position, n);
}

BrdfParams ProceduralMaterials::at(const Vec3f& position, uint32_t prim, int32_t object) const {
  PatternSample s = sample(position, prim, object);
  BrdfParams p;
  p.albedo = s.albedo;
  p.roughness = s.roughness;
  p.metallic = s.metallic;
  return p;
}

}  // namespace iif::synth
