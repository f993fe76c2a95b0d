#include "ipt/clipped_emitters.h"

#include <map>

namespace iif::ipt {

std::vector<ClippedEmitter> clipped_emitters(const Mesh& mesh, const TriangleObservations& obs, const EmitterSet& emitters,
                                             double min_fraction) {
  std::map<int32_t, ClippedEmitter> by_object;
  for (uint32_t t : emitters.emitters.triangles) {
    if (t >= obs.count.size() || t >= mesh.object_id.size() || !obs.count[t]) continue;
    ClippedEmitter& e = by_object[mesh.object_id[t]];
    e.pixels += obs.count[t];
    e.clipped += obs.clipped[t];
  }
  std::vector<ClippedEmitter> out;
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
