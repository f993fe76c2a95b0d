// MaterialField kind "per_object_fit": the frozen base field with the parameter fit's per-object
// transforms applied (docs/method.md §8.1): a = clamp(A a0 + t, 0, 1),
// r = clamp(ar r0 + br, 0.02, 1), m = clamp(am m0 + bm, 0, 1). Scale heads pass through from the
// base field. Points with an unknown object (-1 or out of range) get the base material unchanged.
#pragma once
#include <memory>
#include <vector>

#include "fusion/material_field.h"
#include "ipt/parameter_fit.h"

namespace iif::ipt {

class PerObjectFitField final : public PointwiseTransformField {
 public:
  PerObjectFitField(std::shared_ptr<const MaterialField> base, std::vector<double> transforms);
  std::string kind() const override { return "per_object_fit"; }
  void serialize(Writer& w) const override;
  static std::shared_ptr<const MaterialField> load(Reader& r);  // after the kind tag

  size_t objects() const { return t_.size() / kObjectParams; }
  // kObjectParams numbers of object o: A (row-major 3x3), t (3), ar, br, am, bm.
  const double* transform(size_t o) const { return &t_[o * kObjectParams]; }

 private:
  void apply(const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* inout) const override;
  std::vector<double> t_;
};

void register_per_object_fit_kind();  // idempotent; the parameter-fit node calls it

}  // namespace iif::ipt
