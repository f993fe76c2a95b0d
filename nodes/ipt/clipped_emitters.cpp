#include "ipt/clipped_emitters.h"

#include <map>

#include "ipt/camera_response.h"

namespace iif::ipt {

std::vector<ClippedEmitter> clipped_emitters(const Scene& scene, const GBuffers& gbuffers, const EmitterSet& emitters,
                                             double min_fraction) {
  std::vector<ClippedEmitter> out;
  if (!scene.ldr) return out;
  const Mesh& mesh = scene.mesh;
  std::vector<uint8_t> emitting(mesh.triangles.size(), 0);
  for (uint32_t t : emitters.emitters.triangles)
    if (t < emitting.size()) emitting[t] = 1;
  std::map<int32_t, ClippedEmitter> by_object;
  for (size_t v = 0; v < gbuffers.views.size() && v < scene.views.size(); ++v) {
    const GBuffer& g = gbuffers.views[v];
    const Image& image = scene.views[v].image;
    if (image.width != g.width || image.height != g.height) continue;
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        const GSample& s = g.at(x, y);
        if (!s.valid() || size_t(s.prim) >= emitting.size() || !emitting[size_t(s.prim)]) continue;
        ClippedEmitter& e = by_object[mesh.object_id[size_t(s.prim)]];
        ++e.pixels;
        e.clipped += max_component(rgb_at(image, x, y)) >= kSaturatedPixel;
      }
  }
  for (auto& [object, e] : by_object) {
    if (!(double(e.clipped) > min_fraction * double(e.pixels))) continue;
    e.object = object;
    e.name = object >= 0 && size_t(object) < mesh.object_names.size() ? mesh.object_names[size_t(object)]
                                                                        : "object " + std::to_string(object);
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace iif::ipt
