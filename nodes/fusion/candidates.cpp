#include "fusion/candidates.h"

#include <string>

#include "iif/registry.h"

namespace iif {

void Candidates::serialize(Writer& w) const {
  w.pod<int32_t>(K);
  w.pod<uint64_t>(views.size());
  for (const auto& v : views) {
    w.pod<int32_t>(v.width);
    w.pod<int32_t>(v.height);
    w.vec(v.data);
  }
}

std::shared_ptr<const Candidates> Candidates::deserialize(Reader& r) {
  auto c = std::make_shared<Candidates>();
  c->K = r.pod<int32_t>();
  if (c->K < 0) throw FormatError("Candidates: negative K");
  auto n = r.pod<uint64_t>();
  if (n > r.remaining()) throw FormatError("Candidates: view count exceeds data");
  c->views.resize(n);
  for (auto& v : c->views) {
    v.width = r.pod<int32_t>();
    v.height = r.pod<int32_t>();
    v.data = r.vec<uint8_t>();
    if (v.width < 0 || v.height < 0 ||
        v.data.size() != size_t(c->K) * size_t(v.width) * size_t(v.height) * kCandidateChannels)
      throw FormatError("Candidates: view data size " + std::to_string(v.data.size()) +
                        " does not match K x H x W x 5");
  }
  return c;
}

Hash128 Candidates::compute_hash() const {
  Hasher h;
  h.pod<int32_t>(K).pod<uint64_t>(views.size());
  for (const auto& v : views) h.pod<int32_t>(v.width).pod<int32_t>(v.height).bytes(v.data.data(), v.data.size());
  return h.finish();
}

IIF_REGISTER_TYPE(Candidates);

}  // namespace iif
