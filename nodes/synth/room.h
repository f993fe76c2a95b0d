// A procedural indoor room: walls, floor and ceiling with patterned albedo, furniture built
// from boxes / cylinders / spheres, a glossy dielectric, metallic objects, ceiling-panel and
// lamp emitters. Each object has its own object id (its order in scene.obj). Geometry and
// materials depend only on (preset, seed).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "render/gbuffer.h"
#include "render/path_tracer.h"
#include "scene/scene.h"
#include "synth/materials.h"

namespace iif::synth {

// Size and rendering budget of a generated scene (docs/synthetic-data.md lists the values).
struct RoomPreset {
  std::string name;
  int views = 32;
  int width = 160, height = 120;
  float fov_x_deg = 70.0f;
  int spp = 128;          // path-traced samples per pixel of the HDR images
  int max_depth = 4;      // bounces
  int gt_spp = 256;       // sub-pixel samples averaged into the ground-truth maps (square for stratified)
  SubpixelPattern gt_pattern = SubpixelPattern::Stratified;
  float clamp_radiance = 0;  // path-tracer firefly clamp (0 = unbiased)
};
RoomPreset preset_by_name(const std::string& name);  // tiny | demo | large; throws otherwise
std::vector<std::string> preset_names();

struct ObjectInfo {
  std::string name;
  Vec3f lo, hi;                // axis-aligned bounds
  bool shell = false;          // floor, ceiling or wall
  bool emitter = false;
  Vec3f emission{0.0f};        // radiance of its emitting triangles
};

struct SynthRoom {
  Mesh mesh;
  std::vector<ObjectInfo> objects;
  std::shared_ptr<ProceduralMaterials> materials;
  Emitters emitters;
  Vec3f room_lo, room_hi;      // interior of the room
  // Per triangle emission radiance (0 for non-emitters); the Emit ground truth.
  std::vector<Vec3f> triangle_emission;
};

SynthRoom make_room(uint64_t seed);

}  // namespace iif::synth
