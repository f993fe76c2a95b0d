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
  struct Light {  // one object's emitting triangles: power (area x mean radiance) and area, seen or not
    double power = 0, seen_power = 0, unseen_power = 0, seen_area = 0, unseen_area = 0;
  };
  std::map<int32_t, Light> lights;
  double total_power = 0;
  std::vector<uint8_t> emits(mesh.triangles.size(), 0);
  for (size_t i = 0; i < emitters.emitters.triangles.size(); ++i) {
    const uint32_t t = emitters.emitters.triangles[i];
    if (t >= obs.count.size() || t >= mesh.object_id.size()) continue;
    const int32_t object = mesh.object_id[t];
    const Vec3f le = i < emitters.emitters.radiance.size() ? emitters.emitters.radiance[i] : Vec3f(0);
    const double area = double(triangle_area(mesh, t));
    const double power = area * (double(le.x) + le.y + le.z) / 3.0;
    Light& l = lights[object];
    l.power += power;
    total_power += power;
    ClippedEmitter& e = by_object[object];
    if (!obs.count[t]) {
      l.unseen_power += power;
      l.unseen_area += area;
      continue;
    }
    l.seen_power += power;
    l.seen_area += area;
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
    const Light& l = lights[object];
    e.power_share = total_power > 0 ? l.power / total_power : 0.0;
    e.unseen_share = total_power > 0 ? l.unseen_power / total_power : 0.0;
    e.seen_radiance = l.seen_area > 0 ? l.seen_power / l.seen_area : 0.0;
    e.unseen_radiance = l.unseen_area > 0 ? l.unseen_power / l.unseen_area : 0.0;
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
