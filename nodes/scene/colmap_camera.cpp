#include "scene/colmap_camera.h"

#include <cmath>

namespace iif::scene {

PinholeFromColmap pinhole_from_colmap(const ColmapCamera& c, const std::filesystem::path& file) {
  PinholeFromColmap p;
  p.width = int(c.width);
  p.height = int(c.height);
  const auto& k = c.params;
  switch (c.model) {
    case ColmapModelId::SimplePinhole:
      p.fx = p.fy = float(k[0]), p.cx = float(k[1]), p.cy = float(k[2]);
      break;
    case ColmapModelId::Pinhole:
      p.fx = float(k[0]), p.fy = float(k[1]), p.cx = float(k[2]), p.cy = float(k[3]);
      break;
    case ColmapModelId::SimpleRadial:
      p.fx = p.fy = float(k[0]), p.cx = float(k[1]), p.cy = float(k[2]);
      p.distorted = k[3] != 0;
      break;
    case ColmapModelId::Radial:
      p.fx = p.fy = float(k[0]), p.cx = float(k[1]), p.cy = float(k[2]);
      p.distorted = k[3] != 0 || k[4] != 0;
      break;
    case ColmapModelId::OpenCV:
      p.fx = float(k[0]), p.fy = float(k[1]), p.cx = float(k[2]), p.cy = float(k[3]);
      p.distorted = k[4] != 0 || k[5] != 0 || k[6] != 0 || k[7] != 0;
      break;
    default:
      fail(file, "camera " + std::to_string(c.id) + ": camera model " + colmap_model_name(c.model) +
                     " is not supported (supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV; "
                     "undistort with `colmap image_undistorter` first)");
  }
  if (!(p.fx > 0) || !(p.fy > 0)) fail(file, "camera " + std::to_string(c.id) + ": focal length must be > 0");
  return p;
}

Vec2f colmap_distort(const ColmapCamera& c, Vec2f uv) {
  const auto& k = c.params;
  const double u = uv.x, v = uv.y, r2 = u * u + v * v;
  switch (c.model) {
    case ColmapModelId::SimpleRadial: {
      double d = k[3] * r2;
      return {float(u + u * d), float(v + v * d)};
    }
    case ColmapModelId::Radial: {
      double d = k[3] * r2 + k[4] * r2 * r2;
      return {float(u + u * d), float(v + v * d)};
    }
    case ColmapModelId::OpenCV: {
      double d = k[4] * r2 + k[5] * r2 * r2, p1 = k[6], p2 = k[7];
      return {float(u + u * d + 2 * p1 * u * v + p2 * (r2 + 2 * u * u)),
              float(v + v * d + p1 * (r2 + 2 * v * v) + 2 * p2 * u * v)};
    }
    default:
      return uv;
  }
}

namespace {

// Source position of undistorted pixel (x, y) in the distorted image's sample grid (pixel
// centres at integers), clamped to the image; `outside` counts positions that had to be clamped.
Vec2f source_position(const ColmapCamera& c, const PinholeFromColmap& p, int x, int y, int W, int H, size_t& outside) {
  Vec2f uv{(x + 0.5f - p.cx) / p.fx, (y + 0.5f - p.cy) / p.fy};
  Vec2f d = colmap_distort(c, uv);
  // Continuous position in the distorted image, then to sample-grid coordinates (centres at +0.5).
  float sx = p.fx * d.x + p.cx - 0.5f, sy = p.fy * d.y + p.cy - 0.5f;
  if (sx < -0.5f || sy < -0.5f || sx > W - 0.5f || sy > H - 0.5f) ++outside;
  return {std::clamp(sx, 0.0f, float(W - 1)), std::clamp(sy, 0.0f, float(H - 1))};
}

}  // namespace

std::vector<int32_t> undistort_ids(const std::vector<int32_t>& ids, const ColmapCamera& c) {
  const PinholeFromColmap p = pinhole_from_colmap(c, {});
  const int W = p.width, H = p.height;
  std::vector<int32_t> out(ids.size(), -1);
  size_t outside = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      Vec2f s = source_position(c, p, x, y, W, H, outside);
      out[size_t(y) * W + x] = ids[size_t(std::lround(s.y)) * W + size_t(std::lround(s.x))];
    }
  return out;
}

Image undistort_image(const Image& src, const ColmapCamera& c, size_t& outside) {
  const PinholeFromColmap p = pinhole_from_colmap(c, {});
  Image out(src.width, src.height, src.channels);
  outside = 0;
  const int W = src.width, H = src.height;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const Vec2f s = source_position(c, p, x, y, W, H, outside);
      const float sx = s.x, sy = s.y;
      int x0 = std::min(int(sx), W - 1), y0 = std::min(int(sy), H - 1);
      int x1 = std::min(x0 + 1, W - 1), y1 = std::min(y0 + 1, H - 1);
      float ax = sx - x0, ay = sy - y0;
      for (int ch = 0; ch < src.channels; ++ch) {
        float top = (1 - ax) * src.at(x0, y0, ch) + ax * src.at(x1, y0, ch);
        float bot = (1 - ax) * src.at(x0, y1, ch) + ax * src.at(x1, y1, ch);
        out.at(x, y, ch) = (1 - ay) * top + ay * bot;
      }
    }
  return out;
}

}  // namespace iif::scene
