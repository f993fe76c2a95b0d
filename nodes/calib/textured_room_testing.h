// A small room with a procedural texture, its views rendered by ray casting (Lambertian,
// view-independent, so that every view sees a surface point in the same colour), and poses
// perturbed by a fixed rotation angle and translation: the test bed of the pose refinement.
// Header-only, for tests.
#pragma once
#include <tbb/parallel_for.h>

#include <cmath>
#include <memory>
#include <string>

#include "core/rng.h"
#include "render/ray_scene.h"
#include "render/test_meshes.h"
#include "scene/scene.h"

namespace iif::calib::testing {

// Sum of sinusoids of the world position (wavelengths 0.2-1 m) in three colours: texture at
// every scale the refinement's pyramid uses, and no repetition that could alias a pose.
inline Vec3f texture(const Vec3f& p) {
  const Vec3f dirs[5] = {{1, 0.3f, 0.2f}, {-0.2f, 1, 0.5f}, {0.4f, -0.6f, 1}, {0.8f, 0.8f, -0.3f}, {-0.7f, 0.2f, 0.9f}};
  const float freq[5] = {6.3f, 11.0f, 17.0f, 25.0f, 31.0f};  // rad per metre
  Vec3f c{0.45f, 0.42f, 0.40f};
  for (int i = 0; i < 5; ++i) {
    const float s = std::sin(freq[i] * dot(normalize(dirs[i]), p) + float(i));
    c += Vec3f(0.09f * s, 0.07f * std::sin(freq[i] * dot(normalize(dirs[i]), p) * 0.9f + 2.0f * float(i)), 0.05f * s);
  }
  return c;
}

// Pinhole normalised coordinates of a point that a lens with radial distortion k shows at the
// normalised coordinates (ud, vd): solves (u, v)(1 + k r^2) = (ud, vd) by fixed-point iteration.
inline Vec2f undistorted_normalised(float ud, float vd, float k) {
  float u = ud, v = vd;
  for (int i = 0; i < 20; ++i) {
    const float d = 1 + k * (u * u + v * v);
    u = ud / d, v = vd / d;
  }
  return {u, v};
}

// radial_k != 0: the image a lens with that radial distortion would take (calib/pose_refine.h's
// convention), i.e. each pixel shows what the pinhole camera sees at its undistorted position.
inline Image render_view(const RayScene& rs, const Camera& cam, int supersample, float radial_k = 0) {
  Image im(cam.width, cam.height, 3);
  const Vec3f light = normalize(Vec3f(0.3f, -1.0f, 0.5f));
  tbb::parallel_for(0, cam.height, [&](int y) {
    for (int x = 0; x < cam.width; ++x) {
      Vec3f acc{0, 0, 0};
      for (int sy = 0; sy < supersample; ++sy)
        for (int sx = 0; sx < supersample; ++sx) {
          float px = x + (sx + 0.5f) / supersample, py = y + (sy + 0.5f) / supersample;
          if (radial_k != 0) {
            const Vec2f uv = undistorted_normalised((px - cam.cx) / cam.fx, (py - cam.cy) / cam.fy, radial_k);
            px = cam.fx * uv.x + cam.cx, py = cam.fy * uv.y + cam.cy;
          }
          const Ray r = cam.ray(px, py);
          const Hit h = rs.intersect(r);
          if (!h.valid) continue;
          const Vec3f p = rs.hit_position(h);
          acc += texture(p) * (0.35f + 0.65f * std::abs(dot(h.ng, light)));
        }
      set_rgb(im, x, y, acc / float(supersample * supersample));
    }
  });
  return im;
}

// The test_meshes room (6 boxes) seen by `views` cameras on an ellipse, each looking across the
// room and down to the floor, so that neighbouring views overlap a lot.
// radial_k: the images taken through a lens with that radial distortion (render_view).
inline std::shared_ptr<Scene> textured_room(int views = 12, int width = 160, int height = 120, int supersample = 3,
                                            float radial_k = 0) {
  auto s = std::make_shared<Scene>();
  s->mesh = test_meshes::make_room(6);
  const RayScene rs(s->mesh);
  for (int v = 0; v < views; ++v) {
    const float a = 2 * kPi * float(v) / float(views);
    const Vec3f eye{2.0f * std::cos(a), -0.4f, 2.8f * std::sin(a)};
    const Vec3f target{-1.6f * std::cos(a + 0.5f), 0.9f, -2.4f * std::sin(a + 0.5f)};
    View view;
    view.name = "000_" + std::to_string(1000 + v).substr(1);
    view.camera = test_meshes::look_at(eye, target, {0, -1, 0}, width, height, 1.2f);
    view.image = render_view(rs, view.camera, supersample, radial_k);
    s->views.push_back(std::move(view));
  }
  return s;
}

// Turns `c2w` by exactly `degrees` about a random axis (about the camera centre) and moves the
// centre by exactly `distance` in a random direction.
inline Mat4 perturb(const Mat4& c2w, float degrees, float distance, Pcg32& rng) {
  auto random_unit = [&] {
    Vec3f d;
    do d = {2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1};
    while (dot(d, d) > 1 || dot(d, d) < 1e-3f);
    return normalize(d);
  };
  const Vec3f k = random_unit(), dt = random_unit() * distance;
  const float th = degrees * kPi / 180, c = std::cos(th), s = std::sin(th);
  float R[9];  // Rodrigues
  const float K[9] = {0, -k.z, k.y, k.z, 0, -k.x, -k.y, k.x, 0};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      float kk = 0;
      for (int m = 0; m < 3; ++m) kk += K[i * 3 + m] * K[m * 3 + j];
      R[i * 3 + j] = (i == j ? 1.0f : 0.0f) + s * K[i * 3 + j] + (1 - c) * kk;
    }
  Mat4 out = c2w;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out(i, j) = R[i * 3] * c2w(0, j) + R[i * 3 + 1] * c2w(1, j) + R[i * 3 + 2] * c2w(2, j);
    out(i, 3) = c2w(i, 3) + dt[i];
  }
  return out;
}

}  // namespace iif::calib::testing
