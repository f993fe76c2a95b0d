// Small fixed-size vector/matrix types shared by every domain module.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace iif {

struct Vec2f {
  float x = 0, y = 0;
};

struct Vec3f {
  float x = 0, y = 0, z = 0;
  constexpr Vec3f() = default;
  constexpr Vec3f(float a, float b, float c) : x(a), y(b), z(c) {}
  constexpr explicit Vec3f(float s) : x(s), y(s), z(s) {}
  constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3f operator+(const Vec3f& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3f operator-(const Vec3f& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3f operator*(const Vec3f& o) const { return {x * o.x, y * o.y, z * o.z}; }
  constexpr Vec3f operator/(const Vec3f& o) const { return {x / o.x, y / o.y, z / o.z}; }
  constexpr Vec3f operator*(float s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3f operator/(float s) const { return {x / s, y / s, z / s}; }
  constexpr Vec3f operator-() const { return {-x, -y, -z}; }
  constexpr Vec3f& operator+=(const Vec3f& o) { return *this = *this + o; }
  constexpr Vec3f& operator-=(const Vec3f& o) { return *this = *this - o; }
  constexpr Vec3f& operator*=(const Vec3f& o) { return *this = *this * o; }
  constexpr Vec3f& operator*=(float s) { return *this = *this * s; }
  constexpr bool operator==(const Vec3f&) const = default;
};
constexpr Vec3f operator*(float s, const Vec3f& v) { return v * s; }
constexpr float dot(const Vec3f& a, const Vec3f& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3f cross(const Vec3f& a, const Vec3f& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(const Vec3f& v) { return std::sqrt(dot(v, v)); }
inline Vec3f normalize(const Vec3f& v) {
  float l = length(v);
  return l > 0 ? v / l : Vec3f(0, 0, 1);
}
inline Vec3f vmin(const Vec3f& a, const Vec3f& b) { return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)}; }
inline Vec3f vmax(const Vec3f& a, const Vec3f& b) { return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}; }
inline float max_component(const Vec3f& v) { return std::max(v.x, std::max(v.y, v.z)); }
inline float luminance(const Vec3f& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
// Chromaticity c / luminance(c), each channel clamped to [0.2, 5]: the prior simulator bakes the
// shading's colour in this form and the inverse side reads it back the same way. (1, 1, 1) where the
// luminance is not above 1e-8 or not finite (black or broken).
inline Vec3f clamped_chroma(const Vec3f& c) {
  const float lum = luminance(c);
  if (!(lum > 1e-8f) || !std::isfinite(lum)) return Vec3f(1.0f);
  Vec3f out;
  for (int k = 0; k < 3; ++k) out[k] = std::clamp(c[k] / lum, 0.2f, 5.0f);
  return out;
}
inline bool is_finite(const Vec3f& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Orthonormal basis around a unit normal (Duff et al. 2017, branchless).
struct Frame {
  Vec3f t, b, n;
  explicit Frame(const Vec3f& normal) : n(normal) {
    float sign = std::copysign(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float bb = n.x * n.y * a;
    t = {1.0f + sign * n.x * n.x * a, sign * bb, -sign * n.x};
    b = {bb, sign + n.y * n.y * a, -n.y};
  }
  Vec3f to_world(const Vec3f& l) const { return t * l.x + b * l.y + n * l.z; }
  Vec3f to_local(const Vec3f& w) const { return {dot(w, t), dot(w, b), dot(w, n)}; }
};

// Row-major 4x4 affine transform (camera-to-world poses).
struct Mat4 {
  std::array<float, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  float operator()(int r, int c) const { return m[r * 4 + c]; }
  float& operator()(int r, int c) { return m[r * 4 + c]; }
  Vec3f transform_point(const Vec3f& p) const {
    return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
            m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]};
  }
  Vec3f transform_vector(const Vec3f& v) const {
    return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[4] * v.x + m[5] * v.y + m[6] * v.z,
            m[8] * v.x + m[9] * v.y + m[10] * v.z};
  }
  Vec3f translation() const { return {m[3], m[7], m[11]}; }
  // Inverse of a rigid transform (rotation + translation): [R^T | -R^T t].
  Mat4 rigid_inverse() const {
    Mat4 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r(i, j) = (*this)(j, i);
    Vec3f t = translation();
    for (int i = 0; i < 3; ++i) r(i, 3) = -(r(i, 0) * t.x + r(i, 1) * t.y + r(i, 2) * t.z);
    return r;
  }
};

constexpr float kPi = 3.14159265358979323846f;
constexpr float kInvPi = 1.0f / kPi;

template <class T>
constexpr T clamp01(T v) {
  return std::clamp(v, T(0), T(1));
}

}  // namespace iif
