// A float image (interleaved channels, row-major, top row first) and its 8-bit sibling.
#pragma once
#include <cstdint>
#include <vector>

#include "core/math.h"

namespace iif {

template <class T>
struct ImageT {
  int width = 0, height = 0, channels = 0;
  std::vector<T> data;

  ImageT() = default;
  ImageT(int w, int h, int c, T fill = T(0)) : width(w), height(h), channels(c), data(size_t(w) * h * c, fill) {}
  bool empty() const { return data.empty(); }
  size_t pixels() const { return size_t(width) * height; }
  size_t index(int x, int y, int c = 0) const { return (size_t(y) * width + x) * channels + c; }
  T& at(int x, int y, int c = 0) { return data[index(x, y, c)]; }
  const T& at(int x, int y, int c = 0) const { return data[index(x, y, c)]; }
  bool same_size(const ImageT& o) const { return width == o.width && height == o.height; }
};

using Image = ImageT<float>;
using ImageU8 = ImageT<uint8_t>;

inline Vec3f rgb_at(const Image& im, int x, int y) {
  const float* p = &im.data[im.index(x, y)];
  return im.channels >= 3 ? Vec3f(p[0], p[1], p[2]) : Vec3f(p[0]);
}
inline void set_rgb(Image& im, int x, int y, const Vec3f& c) {
  float* p = &im.data[im.index(x, y)];
  p[0] = c.x;
  if (im.channels >= 3) {
    p[1] = c.y;
    p[2] = c.z;
  }
}

}  // namespace iif
