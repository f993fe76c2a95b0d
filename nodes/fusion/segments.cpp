#include "fusion/segments.h"

#include <string>

#include "iif/registry.h"

namespace iif {

void Segments::serialize(Writer& w) const {
  w.vec(segments);
  w.pod<uint64_t>(pixel_segment.size());
  for (const auto& p : pixel_segment) w.vec(p);
}

std::shared_ptr<const Segments> Segments::deserialize(Reader& r) {
  auto s = std::make_shared<Segments>();
  s->segments = r.vec<Segment>();
  auto n = r.pod<uint64_t>();
  if (n > r.remaining()) throw FormatError("Segments: view count exceeds data");
  s->pixel_segment.resize(n);
  for (auto& p : s->pixel_segment) {
    p = r.vec<int32_t>();
    for (int32_t id : p)
      if (id < -1 || id >= int32_t(s->segments.size()))
        throw FormatError("Segments: pixel segment index " + std::to_string(id) + " out of range");
  }
  return s;
}

IIF_REGISTER_TYPE(Segments);

}  // namespace iif
