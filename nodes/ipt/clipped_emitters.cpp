#include "ipt/clipped_emitters.h"

#include <map>

#include "ipt/brackets.h"
#include "ipt/camera_response.h"

namespace iif::ipt {

std::vector<ClippedEmitter> clipped_emitters(const Scene& scene, const GBuffers& gbuffers, const TriangleObservations& obs,
                                             const EmitterSet& emitters, double min_fraction) {
  if (!scene.ldr) return {};
  const Mesh& mesh = scene.mesh;
  std::map<int32_t, ClippedEmitter> by_object;
  std::vector<uint8_t> emits(mesh.triangles.size(), 0);
  double total_power = 0;
  std::map<int32_t, double> seen_area, unseen_area;
  for (size_t i = 0; i < emitters.emitters.triangles.size(); ++i) {
    const uint32_t t = emitters.emitters.triangles[i];
    if (t >= obs.count.size() || t >= mesh.object_id.size()) continue;
    ClippedEmitter& e = by_object[mesh.object_id[t]];
    e.object = mesh.object_id[t];
    const Vec3f le = i < emitters.emitters.radiance.size() ? emitters.emitters.radiance[i] : Vec3f(0);
    const double power = double(triangle_area(mesh, t)) * (double(le.x) + le.y + le.z) / 3.0;
    e.power_share += power;  // the powers and areas themselves until divided below
    total_power += power;
    (obs.count[t] ? e.seen_radiance : e.unseen_radiance) += power;
    (obs.count[t] ? seen_area[e.object] : unseen_area[e.object]) += double(triangle_area(mesh, t));
    if (!obs.count[t]) {
      e.unseen_share += power;
      continue;
    }
    emits[t] = 1;
    e.pixels += obs.count[t];
    e.clipped += obs.clipped[t];
  }
  const PixelSelection readings = emitter_readings(scene, gbuffers, emits, 1);
  for (const TrainingPixel& p : readings.pixels) {
    const int32_t prim = gbuffers.views[p.view].at(p.x, p.y).prim;
    if (max_component(rgb_at(scene.views[p.view].image, p.x, p.y)) < kSaturatedPixel)
      by_object[mesh.object_id[size_t(prim)]].readings++;
  }
  std::vector<ClippedEmitter> out;
  for (auto& [object, e] : by_object) {
    e.power_share = total_power > 0 ? e.power_share / total_power : 0.0;
    e.unseen_share = total_power > 0 ? e.unseen_share / total_power : 0.0;
    e.seen_radiance = seen_area[object] > 0 ? e.seen_radiance / seen_area[object] : 0.0;
    e.unseen_radiance = unseen_area[object] > 0 ? e.unseen_radiance / unseen_area[object] : 0.0;
    const bool bounded = double(e.clipped) > min_fraction * double(e.pixels) && e.readings < kMinReadings;
    if (!e.holds_unseen_light() && !bounded) continue;
    e.object = object;
    e.name = object >= 0 && size_t(object) < mesh.object_names.size() ? mesh.object_names[size_t(object)]
                                                                        : "object " + std::to_string(object);
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace iif::ipt
