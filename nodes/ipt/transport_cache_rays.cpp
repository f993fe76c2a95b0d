#include "ipt/transport_cache_rays.h"

#include <embree3/rtcore.h>

#include <limits>
#include <stdexcept>
#include <string>

#include "render/embree_packet.h"

namespace iif::ipt {

struct CacheRayScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

CacheRayScene::CacheRayScene(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  check_ray_mesh(mesh, "CacheRayScene");
  Impl& im = *impl_;
  im.device = rtcNewDevice(nullptr);
  if (!im.device) throw std::runtime_error("Embree: rtcNewDevice failed (error " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  im.scene = rtcNewScene(im.device);  // default flags and build quality: see the header
  RTCGeometry geom = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Embree pads buffers it allocates itself (it may read 16 bytes past the last vertex).
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), mesh.positions.size()));
  auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(uint32_t), mesh.triangles.size()));
  if (!vb || !ib) throw std::runtime_error("Embree: buffer allocation failed (error " + std::to_string(int(rtcGetDeviceError(im.device))) + ")");
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    for (int c = 0; c < 3; ++c) vb[3 * i + c] = mesh.positions[i][c];
  for (size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int c = 0; c < 3; ++c) ib[3 * i + c] = mesh.triangles[i][c];
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(im.scene, geom, 0);
  rtcReleaseGeometry(geom);
  rtcCommitScene(im.scene);
  if (RTCError e = rtcGetDeviceError(im.device); e != RTC_ERROR_NONE)
    throw std::runtime_error("Embree error " + std::to_string(int(e)) + " building the transport cache's scene");
}

CacheRayScene::~CacheRayScene() = default;

void CacheRayScene::intersect16(const Ray* rays, size_t n, CacheHits16& out, float tnear) const {
  if (n == 0) return;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);  // incoherent: Embree's hybrid packet / single-ray traversal
  alignas(64) int valid[16];
  alignas(64) RTCRayHit16 rh;
  for (size_t i = 0; i < 16; ++i) {
    const Ray& ray = rays[i < n ? i : n - 1];
    valid[i] = i < n ? -1 : 0;
    set_packet_lane(rh, i, ray, tnear);
  }
  rtcIntersect16(valid, impl_->scene, &ctx, &rh);
  for (size_t i = 0; i < 16; ++i) {
    const bool hit = rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
    out.prim[i] = hit ? int32_t(rh.hit.primID[i]) : -1;
    out.t[i] = rh.ray.tfar[i];
    out.u[i] = rh.hit.u[i];
    out.v[i] = rh.hit.v[i];
  }
}

}  // namespace iif::ipt
