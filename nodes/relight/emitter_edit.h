// Emitter edits for relighting: switch off, rescale or set the emitters of an object, or add
// an area light or a point light. Edits are JSON (the relight node's `edits` parameter):
//
//   {"op": "off",   "object": "lamp"}               object: a name or an id of the scene
//   {"op": "scale", "object": "ceiling_panel_0", "factor": 2.5}
//   {"op": "set",   "object": 4, "radiance": [3, 2, 1]}
//   {"op": "off",   "role": "brightest_emitter"}    role: instead of object, for any scene
//   {"op": "area_light",  "center": [x,y,z], "normal": [0,0,-1], "size": [w, h], "radiance": [r,g,b]}
//   {"op": "point_light", "position": [x,y,z], "intensity": [r,g,b], "radius": 0.02}
//
// Roles select by what the emitters say, so that a graph meant for any scene names none of its
// objects: "all" (every object), "brightest_emitter" / "dimmest_emitter" (the object with the
// largest / smallest emitted power, sum of luminance x area; ties: the lower id). A role that matches no
// object (a scene without emitters) makes the edit a no-op, reported in `EmitterEdit::note`.
// Positions can be given relative to the mesh's bounding box instead: "center_in_bounds" /
// "position_in_bounds": [fx, fy, fz] with 0 = the box's minimum and 1 its maximum per axis.
//
// Added lights are new geometry appended to a copy of the mesh (new objects named
// "relight_area_<i>" / "relight_point_<i>"), so the unchanged path tracer renders them:
//  - an area light is a w x h rectangle (two triangles) centred at `center`, facing `normal`;
//    like every emitter of the path tracer it emits from both sides with radiance `radiance`;
//  - a point light is a small icosphere (320 triangles, `radius`) whose constant radiance is
//    Le = I / (A / 4): by Cauchy's formula a convex body's mean projected area is a quarter
//    of its surface area A, so its mean radiant intensity is I (direction-dependent within
//    about 1% for this tessellation). Explicit delta lights would need a path-tracer change and
//    cannot be hit by BRDF samples; a small sphere keeps MIS working unchanged.
// Added geometry is black (albedo 0): it emits but reflects nothing.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "render/path_tracer.h"
#include "scene/scene.h"

namespace iif {

struct EmitterEdit {
  enum class Op { Off, Scale, Set, AreaLight, PointLight };
  Op op = Op::Scale;
  int32_t object = -1;  // kAllObjects or kNoObject (Off / Scale / Set)
  static constexpr int32_t kAllObjects = -1, kNoObject = -2;
  std::string note;      // why a role matched nothing (the edit is then a no-op)
  float factor = 1;
  Vec3f radiance{0.0f};  // Set, AreaLight; PointLight: intensity
  Vec3f center{0.0f}, normal{0, 0, -1};
  float width = 0.5f, height = 0.5f, radius = 0.02f;
};

// Parses and checks an edit list against the mesh (object names/ids) and resolves roles against
// `emitters`; throws std::invalid_argument naming the entry ("edits[2].factor: expected a number
// >= 0").
std::vector<EmitterEdit> parse_emitter_edits(const nlohmann::json& edits, const Mesh& mesh, const Emitters& emitters);

struct EditedLighting {
  Mesh mesh;                     // the input mesh plus any added light geometry
  Emitters emitters;             // edited emitters, indices into `mesh`
  uint32_t original_triangles = 0;
  int32_t original_objects = 0;  // objects >= this are added lights
};

EditedLighting apply_emitter_edits(const Mesh& mesh, const Emitters& emitters, const std::vector<EmitterEdit>& edits);

}  // namespace iif
