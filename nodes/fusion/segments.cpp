#include "fusion/segments.h"

#include <stdexcept>
#include <string>

#include "fusion/candidates.h"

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

void check_segment_maps(const Candidates& c, const Segments& s, const std::string& who) {
  if (c.views.size() != s.pixel_segment.size())
    throw std::invalid_argument(who + ": " + std::to_string(c.views.size()) + " candidate views but " +
                                std::to_string(s.pixel_segment.size()) + " segment views");
  for (size_t v = 0; v < c.views.size(); ++v) {
    const size_t pixels = size_t(c.views[v].width) * size_t(c.views[v].height);
    if (s.pixel_segment[v].size() == pixels) continue;
    if (!c.has_view(v))
      throw std::invalid_argument(who + ": view " + std::to_string(v) +
                                  " has no candidates (an exposure bracket) but a segment map: connect the "
                                  "candidates to fusion.segments' input 'candidates'");
    throw std::invalid_argument(who + ": view " + std::to_string(v) + ": candidates are " +
                                std::to_string(c.views[v].width) + "x" + std::to_string(c.views[v].height) +
                                ", the segment map has " + std::to_string(s.pixel_segment[v].size()) + " pixels");
  }
}

}  // namespace iif
