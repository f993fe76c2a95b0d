// Scene meshes from files, with per-triangle object ids.
//
// OBJ (tinyobjloader): object_from = Group gives one object per distinct `o`/`g` name, in order
// of first appearance (faces before any group form the object "default"); Material gives one
// object per distinct `usemtl` name, in order of first appearance (faces without one form
// "default", last). The .mtl file is not needed: names come from the OBJ's `usemtl` lines.
// PLY (io/ply.h): a scalar face property (object_id, label, ...) gives the object of each face;
// object index = the value itself (names "object_<k>"), negative values form "unlabeled", last.
// Without such a property every face is object 0 ("scene").
#pragma once
#include <filesystem>
#include <string>

#include "scene/load_common.h"
#include "scene/scene.h"

namespace iif::scene {

Mesh load_obj_mesh(const std::filesystem::path& path, ObjectFrom from, LoadReport& report);
// `face_property`: empty = the first of object_id, objectId, instance, instance_id, label,
// segment_id, material_index present.
// `labelled`: when given, receives whether a face property gave the ids, and the "whole mesh is
// object 0" warning is left to the caller.
Mesh load_ply_mesh(const std::filesystem::path& path, const std::string& face_property, LoadReport& report,
                   bool* labelled = nullptr);

// Checks and cleans a loaded mesh, naming `file` in every error: refuses an empty mesh,
// non-finite vertices, vertex indices or object ids out of range; drops degenerate triangles
// (repeated vertex, zero-length edge, or sin(angle) < 1e-7), counted in the report with a warning.
void finalize_mesh(Mesh& mesh, const std::filesystem::path& file, LoadReport& report);

}  // namespace iif::scene
