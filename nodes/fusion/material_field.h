// A material field: base albedo / roughness / metallic (and their Laplace scales) at 3D surface
// points. The NGP fusion, the baselines and the per-object fit all produce one; rendering,
// evaluation, the lighting solve and export query it.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/math.h"
#include "iif/value.h"

namespace iif {

struct MaterialSample {
  Vec3f albedo{0.5f};
  float roughness = 1.0f, metallic = 0.0f;
  Vec3f albedo_scale{0.01f};  // Laplace scale heads (uncertainty); 0.01 is the floor
  float roughness_scale = 0.01f, metallic_scale = 0.01f;
};

class MaterialField : public TypedValue<MaterialField> {
 public:
  static constexpr const char* kTypeName = "MaterialField";
  static constexpr uint32_t kTypeVersion = 1;
  static constexpr const char* kTypeDoc = "material (base albedo/roughness/metallic + scales) queryable at 3D points";

  // Queries n points. `view` is the index of the view being rendered, or -1 for a novel camera;
  // 3D fields ignore it (only the per-view raw-candidate baseline uses it). object may be -1.
  virtual void query(int view, const Vec3f* points, const int32_t* objects, size_t n,
                     MaterialSample* out) const = 0;
  virtual std::string kind() const = 0;  // "ngp", "per_object_mean", ... (serialised tag)

  // A field that is a pointwise transform of another one (the parameter fit's per-object affine
  // over the fused field; the albedo refinement's per-cell corrections over the fit's) names the
  // root of that chain here — the first field that is not itself a transform — and
  // transform_samples() applies the whole chain in place to the root's answers for the same
  // points: query() equals root.query() followed by transform_samples(). A renderer that wants
  // the maps of both fields then queries the network once per point (fusion.render_maps'
  // base_maps). nullptr: this field transforms no other.
  virtual const MaterialField* transform_base() const { return nullptr; }
  virtual void transform_samples(const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* inout) const {
    (void)points, (void)objects, (void)n, (void)inout;
  }

  // Implementations serialise their kind() first; deserialize() dispatches on it.
  static std::shared_ptr<const MaterialField> deserialize(Reader& r);
  using Loader = std::shared_ptr<const MaterialField> (*)(Reader&);
  static void register_kind(const std::string& kind, Loader loader);  // call from a static initialiser
};

// The mechanism behind transform_base() / transform_samples() for a field that is a pointwise
// transform of a base field (the per-object fit, the albedo refinement): query() is the base's
// query followed by apply(); transform_base() is the base's chain root (the base itself when it
// transforms nothing); transform_samples() applies the chain below this field, then apply().
class PointwiseTransformField : public MaterialField {
 public:
  void query(int view, const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* out) const final {
    base_->query(view, points, objects, n, out);
    apply(points, objects, n, out);
  }
  const MaterialField* transform_base() const final {
    return base_->transform_base() ? base_->transform_base() : base_.get();
  }
  void transform_samples(const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* inout) const final {
    base_->transform_samples(points, objects, n, inout);
    apply(points, objects, n, inout);
  }
  const MaterialField& base() const { return *base_; }

 protected:
  // who names the field in the error for a missing base.
  PointwiseTransformField(std::shared_ptr<const MaterialField> base, const char* who) : base_(std::move(base)) {
    if (!base_) throw std::invalid_argument(std::string(who) + ": no base field");
  }
  // This field's own transform, in place, of the answers at these points (objects may be null).
  virtual void apply(const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* inout) const = 0;

 private:
  std::shared_ptr<const MaterialField> base_;
};

}  // namespace iif
