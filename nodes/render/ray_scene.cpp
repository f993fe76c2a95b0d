#include "render/ray_scene.h"
#include "render/embree_packet.h"

#include <embree3/rtcore.h>

#include <stdexcept>
#include <string>

#if defined(__x86_64__) || defined(_M_X64) || defined(__i386__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#define IIF_HAVE_MXCSR 1
#endif

namespace iif {

void enable_ftz_daz() {
#ifdef IIF_HAVE_MXCSR
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
#endif
}

FtzDazScope::FtzDazScope() {
#ifdef IIF_HAVE_MXCSR
  saved_ = _mm_getcsr();
  enable_ftz_daz();
#endif
}
FtzDazScope::~FtzDazScope() {
#ifdef IIF_HAVE_MXCSR
  _mm_setcsr(saved_);
#endif
}

namespace {

void embree_error(void*, RTCError code, const char* str) {
  // Errors surface through rtcGetDeviceError checks below; this only keeps Embree quiet.
  (void)code;
  (void)str;
}

void check(RTCDevice device, const char* what) {
  RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE) throw std::runtime_error(std::string("Embree error ") + std::to_string(int(e)) + " in " + what);
}

}  // namespace

struct RayScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Vec3f> unit_normal;  // per triangle, from the winding (p1 - p0) x (p2 - p0)
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

void check_ray_mesh(const Mesh& mesh, const char* who) {
  if (mesh.triangles.empty() || mesh.positions.empty())
    throw std::invalid_argument(std::string(who) + ": the mesh is empty");
  for (const auto& t : mesh.triangles)
    for (uint32_t i : t)
      if (i >= mesh.positions.size())
        throw std::invalid_argument(std::string(who) + ": triangle vertex index " + std::to_string(i) +
                                    " out of range (" + std::to_string(mesh.positions.size()) + " vertices)");
}

RayScene::RayScene(const Mesh& mesh) : RayScene(mesh, true) {}

RayScene::RayScene(const Mesh& mesh, bool robust) : impl_(std::make_unique<Impl>()), mesh_(mesh) {
  check_ray_mesh(mesh, "RayScene");

  lo_ = Vec3f(std::numeric_limits<float>::infinity());
  hi_ = Vec3f(-std::numeric_limits<float>::infinity());
  for (const auto& p : mesh.positions) {
    lo_ = vmin(lo_, p);
    hi_ = vmax(hi_, p);
  }
  // Offset for secondary rays: relative to the scene's size and to the magnitude of its
  // coordinates (float spacing grows with |x|), with an absolute floor.
  Vec3f ext = hi_ - lo_;
  float scale = std::max(max_component(ext), std::max(max_component(vmax(-lo_, lo_)), max_component(vmax(-hi_, hi_))));
  eps_ = std::max(1e-6f, 2e-5f * scale);

  Impl& im = *impl_;
  im.device = rtcNewDevice(nullptr);
  if (!im.device) throw std::runtime_error("Embree: rtcNewDevice failed (error " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  rtcSetDeviceErrorFunction(im.device, embree_error, nullptr);
  im.scene = rtcNewScene(im.device);
  if (robust) rtcSetSceneFlags(im.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(im.scene, RTC_BUILD_QUALITY_HIGH);

  RTCGeometry geom = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
  // Embree pads buffers it allocates itself (it may read 16 bytes at the last vertex).
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), mesh.positions.size()));
  auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(uint32_t), mesh.triangles.size()));
  check(im.device, "buffer allocation");
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    vb[3 * i] = mesh.positions[i].x;
    vb[3 * i + 1] = mesh.positions[i].y;
    vb[3 * i + 2] = mesh.positions[i].z;
  }
  im.unit_normal.resize(mesh.triangles.size());
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    ib[3 * i] = t[0];
    ib[3 * i + 1] = t[1];
    ib[3 * i + 2] = t[2];
    const Vec3f& p0 = mesh.positions[t[0]];
    im.unit_normal[i] = normalize(cross(mesh.positions[t[1]] - p0, mesh.positions[t[2]] - p0));
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(im.scene, geom, 0);
  rtcReleaseGeometry(geom);
  rtcCommitScene(im.scene);
  check(im.device, "scene build");
}

RayScene::~RayScene() = default;

const Vec3f& RayScene::triangle_normal(uint32_t prim) const { return impl_->unit_normal[prim]; }

Vec3f RayScene::hit_position(const Hit& hit) const {
  const auto& t = mesh_.triangles[hit.prim];
  const Vec3f& p0 = mesh_.positions[t[0]];
  const Vec3f& p1 = mesh_.positions[t[1]];
  const Vec3f& p2 = mesh_.positions[t[2]];
  return p0 * (1.0f - hit.u - hit.v) + p1 * hit.u + p2 * hit.v;
}

namespace {

inline void fill_ray(RTCRay& r, const Ray& ray, float tnear, float tfar) {
  r.org_x = ray.origin.x;
  r.org_y = ray.origin.y;
  r.org_z = ray.origin.z;
  r.dir_x = ray.dir.x;
  r.dir_y = ray.dir.y;
  r.dir_z = ray.dir.z;
  r.tnear = tnear;
  r.tfar = tfar;
  r.time = 0;
  r.mask = 0xFFFFFFFFu;
  r.id = 0;
  r.flags = 0;
}

}  // namespace

Hit RayScene::intersect(const Ray& ray, float tnear, float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  fill_ray(rh.ray, ray, tnear, tfar);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  Hit h;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  h.valid = true;
  h.t = rh.ray.tfar;
  h.prim = rh.hit.primID;
  h.u = rh.hit.u;
  h.v = rh.hit.v;
  h.ng = impl_->unit_normal[h.prim];
  return h;
}

bool RayScene::occluded(const Vec3f& origin, const Vec3f& dir, float tfar, float tnear) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  fill_ray(r, Ray{origin, dir}, tnear, tfar);
  rtcOccluded1(impl_->scene, &ctx, &r);
  return r.tfar < 0;  // Embree sets tfar = -inf on a hit
}

void RayScene::intersect_many(const Ray* rays, Hit* hits, size_t n, float tnear) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  static_assert(kPacket == 16, "rtcIntersect16 packets");
  for (size_t base = 0; base < n; base += kPacket) {
    size_t m = std::min<size_t>(kPacket, n - base);
    alignas(64) int valid[16];
    alignas(64) RTCRayHit16 rh;
    for (size_t i = 0; i < 16; ++i) {
      const Ray& ray = rays[base + std::min(i, m - 1)];
      valid[i] = i < m ? -1 : 0;
      set_packet_lane(rh, i, ray, tnear);
    }
    rtcIntersect16(valid, impl_->scene, &ctx, &rh);
    for (size_t i = 0; i < m; ++i) {
      Hit& h = hits[base + i];
      h = Hit{};
      if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
      h.valid = true;
      h.t = rh.ray.tfar[i];
      h.prim = rh.hit.primID[i];
      h.u = rh.hit.u[i];
      h.v = rh.hit.v[i];
      h.ng = impl_->unit_normal[h.prim];
    }
  }
}

}  // namespace iif
