// The synthetic room's ground-truth materials: one PatternSpec per object, evaluated at a hit
// point. The same object drives the path tracer (through MaterialSource) and the
// ground-truth BaseCol / Roughness / Metallic maps, so the two can never disagree.
#pragma once
#include <vector>

#include "render/path_tracer.h"
#include "scene/scene.h"
#include "synth/procedural.h"

namespace iif::synth {

class ProceduralMaterials final : public MaterialSource {
 public:
  ProceduralMaterials() = default;
  // Keeps a copy of the per-triangle geometric normals (planar patterns need them), so the
  // object stays valid independently of the mesh it was built from.
  ProceduralMaterials(const Mesh& mesh, std::vector<PatternSpec> per_object);

  BrdfParams at(const Vec3f& position, uint32_t prim, int32_t object) const override;
  PatternSample sample(const Vec3f& position, uint32_t prim, int32_t object) const;

  const std::vector<PatternSpec>& specs() const { return specs_; }

 private:
  std::vector<PatternSpec> specs_;
  std::vector<Vec3f> face_normal_;
};

}  // namespace iif::synth
