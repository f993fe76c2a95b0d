// One lane of an Embree 16-wide ray-hit packet, filled the way every packet query here needs
// it (no time, all masks, no flags, no hit yet). Shared by RayScene::intersect_many and the
// transport cache's own scene (ipt/transport_cache_rays), so the two cannot drift apart.
#pragma once
#include <embree3/rtcore.h>

#include <cstddef>
#include <limits>

#include "render/ray_scene.h"

namespace iif {

inline void set_packet_lane(RTCRayHit16& rh, size_t i, const Ray& ray, float tnear) {
  rh.ray.org_x[i] = ray.origin.x;
  rh.ray.org_y[i] = ray.origin.y;
  rh.ray.org_z[i] = ray.origin.z;
  rh.ray.dir_x[i] = ray.dir.x;
  rh.ray.dir_y[i] = ray.dir.y;
  rh.ray.dir_z[i] = ray.dir.z;
  rh.ray.tnear[i] = tnear;
  rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
  rh.ray.time[i] = 0;
  rh.ray.mask[i] = 0xFFFFFFFFu;
  rh.ray.id[i] = unsigned(i);
  rh.ray.flags[i] = 0;
  rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
}

}  // namespace iif
