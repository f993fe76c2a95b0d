// Objects of a mesh that carries no labels: its connected components.
//
// The per-object stages (affine alignment's segments, the parameter fit, the relighting roles)
// need objects; a reconstruction mesh without per-face labels still falls apart into pieces
// where the scanner saw separate things (a chair standing free of the floor, a picture frame
// off the wall), so each connected piece is taken as one object. Triangles are connected when
// they share a vertex; vertices at exactly the same position count as one (OBJ exporters
// often duplicate vertices along seams). What this means for the method: a room scanned as one
// watertight surface is one object, so the fit gets one roughness/metallic transform for the
// whole room; label the faces (PLY `label`/`object_id`, OBJ groups) to get per-object fits.
#pragma once
#include <cstddef>

#include "scene/scene.h"

namespace iif::scene {

// Components with fewer than this many triangles (floaters, scanning debris) are merged into
// one object "small_components", so that hundreds of specks do not each become an object with
// too few pixels for a fit of its own.
constexpr size_t kMinComponentTriangles = 16;

// Replaces the mesh's objects by its connected components, largest first ("component_0", ...),
// then "small_components" when any component is below `min_triangles`. Returns the number of
// components found (before merging the small ones).
size_t objects_from_components(Mesh& mesh, size_t min_triangles = kMinComponentTriangles);

}  // namespace iif::scene
