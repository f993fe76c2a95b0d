// Images inside serialised values (Scene, MaterialMaps, material fields): extents then pixels.
#pragma once
#include <string>

#include "core/image.h"
#include "iif/serialize.h"

namespace iif {

inline void serialize_image(Writer& w, const Image& im) {
  w.pod<int32_t>(im.width);
  w.pod<int32_t>(im.height);
  w.pod<int32_t>(im.channels);
  w.vec(im.data);
}

// `owner` names the value being read, for the error message.
inline Image deserialize_image(Reader& r, const char* owner) {
  Image im;
  im.width = r.pod<int32_t>();
  im.height = r.pod<int32_t>();
  im.channels = r.pod<int32_t>();
  im.data = r.vec<float>();
  if (im.width < 0 || im.height < 0 || im.channels < 0 ||
      im.data.size() != size_t(im.width) * size_t(im.height) * size_t(im.channels))
    throw FormatError(std::string(owner) + ": image size does not match its extents");
  return im;
}

}  // namespace iif
