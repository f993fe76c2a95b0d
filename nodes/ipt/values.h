// Engine values produced by the inverse-path-tracing nodes (besides SurfaceLightField,
// TransportCache and the per-object MaterialField, which have their own headers).
//   EmitterSet      "EmitterSet"      emitting triangles + RGB radiance (wraps render's Emitters)
//   CameraResponse  "CameraResponse"  the fitted (or assumed) camera response
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "iif/value.h"
#include "ipt/camera_response.h"
#include "render/emitters.h"

namespace iif::ipt {

// An emitter the lighting solve placed on surfaces no view observes (ipt/emitter_columns.h): one
// piece of an object's never-observed triangles with one RGB radiance. Its triangles are in
// EmitterSet::emitters like every other emitter; this is the report of what was inferred unseen.
struct UnobservedEmitter {
  int32_t object = -1;
  uint32_t triangles = 0;  // how many
  float area = 0;          // m^2 (scene units squared)
  Vec3f radiance;          // W / (m^2 sr), both sides
  Vec3f power() const { return radiance * (2.0f * 3.14159265f * area); }  // Lambertian, both sides
};

class EmitterSet final : public TypedValue<EmitterSet> {
 public:
  static constexpr const char* kTypeName = "EmitterSet";
  static constexpr uint32_t kTypeVersion = 2;  // v2: unobserved
  static constexpr const char* kTypeDoc = "emitting triangles with constant double-sided RGB radiance";
  Emitters emitters;                  // what the path tracer takes
  std::vector<uint32_t> pruned;       // detected triangles dropped (no signal / < 5% of the strongest)
  std::vector<UnobservedEmitter> unobserved;  // the emitters among `emitters` that no view sees
  void serialize(Writer& w) const override {
    w.vec(emitters.triangles);
    w.vec(emitters.radiance);
    w.vec(pruned);
    w.vec(unobserved);
  }
  static std::shared_ptr<const EmitterSet> deserialize(Reader& r) {
    auto e = std::make_shared<EmitterSet>();
    e->emitters.triangles = r.vec<uint32_t>();
    e->emitters.radiance = r.vec<Vec3f>();
    e->pruned = r.vec<uint32_t>();
    e->unobserved = r.vec<UnobservedEmitter>();
    if (e->emitters.triangles.size() != e->emitters.radiance.size())
      throw FormatError("EmitterSet: triangle and radiance counts differ");
    return e;
  }
};

// CameraResponse::source of a response measured from differently exposed views (ipt.exposure_response).
inline constexpr const char* kExposuresSource = "exposures";

class CameraResponse final : public TypedValue<CameraResponse> {
 public:
  static constexpr const char* kTypeName = "CameraResponse";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "monotone per-channel camera response (identity for HDR input)";
  CameraResponse() = default;
  CameraResponse(MonotoneCrf c, bool f, std::string src) : crf(std::move(c)), fitted(f), source(std::move(src)) {}
  MonotoneCrf crf;            // the parametric curve (forward/inverse)
  bool fitted = false;        // false: an assumption (a gamma guess, the initial curve, identity for HDR)
  std::string source;         // "fit", "exposures", "truth", "gamma guess", "initial", "identity (HDR)"
  CrfTable table(int samples = 1024) const { return crf.table(samples); }  // 3 x 1024 like crf.npy
  void serialize(Writer& w) const override {
    w.pod<int32_t>(crf.intervals());
    w.vec(crf.params());
    w.pod<uint8_t>(fitted);
    w.str(source);
  }
  static std::shared_ptr<const CameraResponse> deserialize(Reader& r) {
    int k = r.pod<int32_t>();
    if (k < 1 || k > 4096) throw FormatError("CameraResponse: bad interval count");
    auto u = r.vec<double>();
    if (u.size() != 3 * size_t(k)) throw FormatError("CameraResponse: parameter count mismatch");
    MonotoneCrf c(k);
    c.set_params(u);
    bool f = r.pod<uint8_t>() != 0;
    return std::make_shared<CameraResponse>(std::move(c), f, r.str());
  }
};

}  // namespace iif::ipt
