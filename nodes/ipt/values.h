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
#include "render/path_tracer.h"

namespace iif::ipt {

class EmitterSet final : public TypedValue<EmitterSet> {
 public:
  static constexpr const char* kTypeName = "EmitterSet";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "emitting triangles with constant double-sided RGB radiance";
  Emitters emitters;                  // what the path tracer takes
  std::vector<uint32_t> pruned;       // detected triangles dropped (no signal / < 5% of the strongest)
  void serialize(Writer& w) const override {
    w.vec(emitters.triangles);
    w.vec(emitters.radiance);
    w.vec(pruned);
  }
  static std::shared_ptr<const EmitterSet> deserialize(Reader& r) {
    auto e = std::make_shared<EmitterSet>();
    e->emitters.triangles = r.vec<uint32_t>();
    e->emitters.radiance = r.vec<Vec3f>();
    e->pruned = r.vec<uint32_t>();
    if (e->emitters.triangles.size() != e->emitters.radiance.size())
      throw FormatError("EmitterSet: triangle and radiance counts differ");
    return e;
  }
};

class CameraResponse final : public TypedValue<CameraResponse> {
 public:
  static constexpr const char* kTypeName = "CameraResponse";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "monotone per-channel camera response (identity for HDR input)";
  CameraResponse() = default;
  CameraResponse(MonotoneCrf c, bool f, std::string src) : crf(std::move(c)), fitted(f), source(std::move(src)) {}
  MonotoneCrf crf;            // the parametric curve (forward/inverse)
  bool fitted = false;        // false: an assumption (gamma 2.2 guess, or identity for HDR)
  std::string source;         // "gamma2.2", "fit", "identity (HDR)", "truth"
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
