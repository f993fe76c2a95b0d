// From a COLMAP camera to our pinhole Camera, undistorting images where the model has lens
// distortion. Taken: SIMPLE_PINHOLE, PINHOLE (exact, no resampling), SIMPLE_RADIAL, RADIAL,
// OPENCV (the images are resampled into the pinhole camera with the same f, cx, cy and size).
// Every other model (fisheye models, FULL_OPENCV, FOV, THIN_PRISM_FISHEYE) is refused by name:
// their images would need a different output camera than one with the same intrinsics.
//
// Distortion as COLMAP defines it (src/base/camera_models.h), on normalised coordinates
// (u, v) = ((x - cx)/fx, (y - cy)/fy) of the undistorted image, r² = u² + v²:
//   SIMPLE_RADIAL  f, cx, cy, k        d = k r²
//   RADIAL         f, cx, cy, k1, k2   d = k1 r² + k2 r⁴
//   OPENCV         fx, fy, cx, cy, k1, k2, p1, p2
//                  u' = u (1 + k1 r² + k2 r⁴) + 2 p1 u v + p2 (r² + 2u²)
//                  v' = v (1 + k1 r² + k2 r⁴) + p1 (r² + 2v²) + 2 p2 u v
// The undistorted image at pixel position (x, y) is the distorted image sampled (bilinear) at
// (fx u' + cx, fy v' + cy). Positions that fall outside the distorted image take the nearest
// edge pixel and are counted (a warning names how many).
#pragma once
#include <string>

#include "core/image.h"
#include "scene/colmap_model.h"
#include "scene/scene.h"

namespace iif::scene {

struct PinholeFromColmap {
  float fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  bool distorted = false;  // the model has distortion terms (the images must be resampled)
};

// Pinhole intrinsics of a camera; throws LoadError naming `file` and the camera for a model
// we do not take.
PinholeFromColmap pinhole_from_colmap(const ColmapCamera& cam, const std::filesystem::path& file);

// Distorted normalised coordinates of undistorted (u, v) for the camera's model.
Vec2f colmap_distort(const ColmapCamera& cam, Vec2f uv);

// Resamples `distorted` (cam.width x cam.height) into the pinhole camera with the same
// intrinsics. `outside` receives the number of output pixels that sampled outside the image.
Image undistort_image(const Image& distorted, const ColmapCamera& cam, size_t& outside);

// The same resampling for a per-pixel object id map (row-major, cam.width x cam.height), with
// the nearest source pixel instead of bilinear interpolation (ids must not blend).
std::vector<int32_t> undistort_ids(const std::vector<int32_t>& ids, const ColmapCamera& cam);

}  // namespace iif::scene
