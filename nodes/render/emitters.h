// The emitters the path tracer lights a scene with: plain data, in a header of its own so that
// the values that carry them (ipt::EmitterSet) and plugins (the SDK's domain component,
// nodes/domain_sdk.json) read them without the path tracer and Embree.
#pragma once
#include <cstdint>
#include <vector>

#include "core/math.h"

namespace iif {

// Emitting triangles, each with a constant double-sided radiance.
struct Emitters {
  std::vector<uint32_t> triangles;  // indices into the scene's Mesh::triangles
  std::vector<Vec3f> radiance;      // W / (m^2 sr), one per triangle, both sides
  bool empty() const { return triangles.empty(); }
};

}  // namespace iif
