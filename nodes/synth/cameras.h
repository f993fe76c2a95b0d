// Camera placement inside the synthetic room, driven by measured coverage: many candidate
// poses (random free-space positions, each aimed at a random point of one object, cycling
// over all objects) are probed with low-resolution pixel-centre G-buffers, then views are
// picked greedily until every object is seen by `min_views_per_object` views (where the
// geometry allows it), and the remaining views go to the poses farthest from those chosen.
#pragma once
#include <cstdint>
#include <vector>

#include "render/ray_scene.h"
#include "scene/scene.h"
#include "synth/room.h"

namespace iif::synth {

struct CameraPlacementOptions {
  int views = 32;
  int width = 160, height = 120;
  float fov_x_deg = 70.0f;
  int candidates_per_view = 8;
  int probe_width = 64;            // probe G-buffer width (height keeps the aspect)
  float min_fraction = 0.002f;     // an object counts as seen when it covers this image fraction
  int min_views_per_object = 3;
  float wall_margin = 0.35f;       // metres between a camera and the walls
  float min_height = 0.9f, max_height = 2.0f;

  // The preset's view count, resolution and field of view; the rest default.
  static CameraPlacementOptions for_preset(const RoomPreset& preset) {
    CameraPlacementOptions o;
    o.views = preset.views;
    o.width = preset.width;
    o.height = preset.height;
    o.fov_x_deg = preset.fov_x_deg;
    return o;
  }
};

// Pinhole camera at eye looking at target, world z up, OpenCV axes, fx = fy, principal point
// at the image centre (the FIPT layout needs cx = W/2, cy = H/2).
Camera look_at(const Vec3f& eye, const Vec3f& target, int width, int height, float fov_x_deg);

// Per view, the number of pixel-centre samples that hit each object.
struct Coverage {
  std::vector<std::vector<int64_t>> pixels;  // [view][object]
  std::vector<int> views_per_object;          // views where the object covers >= min_fraction
  int min_views() const;
};
Coverage measure_coverage(const RayScene& rays, const std::vector<Camera>& cameras, size_t num_objects,
                          float min_fraction);

std::vector<Camera> place_cameras(const SynthRoom& room, const RayScene& rays, const CameraPlacementOptions& options,
                                  uint64_t seed);

// A capture path for structure from motion (the COLMAP study, docs/results.md): `views` cameras
// walking once around an ellipse inside the room (`wall_margin` + 0.25 m from the walls, moved
// toward the centre while inside a furniture box), each looking across the room at a point just
// past its centre, the height rising and falling between min_height and max_height. Neighbours
// see mostly the same surfaces from a few degrees apart, which SIFT matching needs and the
// coverage placement (views as different as possible) does not give.
std::vector<Camera> orbit_cameras(const SynthRoom& room, const CameraPlacementOptions& options);

}  // namespace iif::synth
