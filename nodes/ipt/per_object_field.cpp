#include "ipt/per_object_field.h"

#include <mutex>
#include <stdexcept>

namespace iif::ipt {

PerObjectFitField::PerObjectFitField(std::shared_ptr<const MaterialField> base, std::vector<double> transforms)
    : PointwiseTransformField(std::move(base), "PerObjectFitField"), t_(std::move(transforms)) {
  if (t_.size() % kObjectParams) throw std::invalid_argument("PerObjectFitField: transforms not a multiple of 16");
}

void PerObjectFitField::apply(const Vec3f* /*points*/, const int32_t* objects, size_t n, MaterialSample* inout) const {
  const size_t no = this->objects();
  for (size_t i = 0; i < n; ++i) {
    int32_t o = objects ? objects[i] : -1;
    if (o < 0 || size_t(o) >= no) continue;
    Vec3f a;
    float r, m;
    apply_object_transform(transform(size_t(o)), inout[i].albedo, inout[i].roughness, inout[i].metallic, a, r, m);
    inout[i].albedo = a;
    inout[i].roughness = r;
    inout[i].metallic = m;
  }
}

void PerObjectFitField::serialize(Writer& w) const {
  w.str(kind());
  base().serialize(w);
  w.vec(t_);
}

std::shared_ptr<const MaterialField> PerObjectFitField::load(Reader& r) {
  auto base = MaterialField::deserialize(r);
  auto t = r.vec<double>();
  if (t.size() % kObjectParams) throw FormatError("per_object_fit: transform count not a multiple of 16");
  return std::make_shared<PerObjectFitField>(std::move(base), std::move(t));
}

void register_per_object_fit_kind() {
  static std::once_flag once;
  std::call_once(once, [] { MaterialField::register_kind("per_object_fit", &PerObjectFitField::load); });
}

namespace {
// Also at static-initialisation time, so a cached entry loads before any fit node ran.
[[maybe_unused]] const bool registered = (register_per_object_fit_kind(), true);
}  // namespace

}  // namespace iif::ipt
