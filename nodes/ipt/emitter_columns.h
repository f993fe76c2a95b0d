// The unknowns of the lighting solve beyond one per detected triangle.
//
// Never-observed surfaces (issue 13): a triangle that no training view hits at a pixel centre
// cannot be detected from its pixels, yet real rooms are often lit by ceiling panels outside
// every frame. The published solve only knows the detected emitters (docs/method.md §6.5), so the
// light of such a panel was explained downstream as brighter albedo. Here every object's
// never-observed triangles become candidate emitters, one unknown RGB radiance per connected piece
// (triangles that share a vertex position) and at most `max_per_object` pieces per object: the
// largest by area, the rest joined into the last. The lighting solve charges them a sparsity prior
// (LightingOptions::sparsity), so they emit only when the observed surfaces receive light the seen
// emitters do not explain.
//
// Grouping by object: when detection flags most of the scene (every LDR pixel saturated) one
// unknown per triangle makes a dense n x n normal matrix of thousands of unknowns; the lighting
// node then gives each object's detected triangles one shared unknown (columns_by_object).
#pragma once
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"

namespace iif::ipt {

struct UnobservedGroup {
  int32_t object = -1;
  std::vector<uint32_t> triangles;  // ascending
  float area = 0;                    // summed triangle area
};

// observed_count: per triangle, the pixels that see it (TriangleObservations::count). Groups in
// ascending (object, first triangle) order; zero-area triangles are left out.
std::vector<UnobservedGroup> unobserved_groups(const Mesh& mesh, const std::vector<uint32_t>& observed_count,
                                               int max_per_object);

// One column per object among `triangles`: column_of[i] is triangle i's column; column_object
// receives each column's object (in order of first appearance).
std::vector<uint32_t> columns_by_object(const Mesh& mesh, const std::vector<uint32_t>& triangles,
                                        std::vector<int32_t>& column_object);

// The candidate set of one lighting-solve round: the triangles the transport is built over
// (ascending, the EmitterGeometry order) and the unknown (column) each one shares.
struct SolveColumns {
  std::vector<uint32_t> triangles;     // ascending
  std::vector<uint32_t> column_of;     // per triangle
  std::vector<int32_t> column_object;  // per column: the object its triangles belong to
  std::vector<int32_t> column_group;   // per column: index into the round's UnobservedGroups, or -1
  std::vector<Vec3f> init;             // per column: starting emission (iterative method)
  size_t columns() const { return column_object.size(); }
  // Per column, the object id the lighting solve's object_smoothing ties together: the object
  // for single triangles, a distinct negative id per never-observed piece (its own unknown).
  std::vector<int32_t> smoothing_groups() const;
  // NEE selection weight per triangle (x its area, EmitterGeometry): the never-observed pieces
  // share `unobserved_share` of the light samples when there are seen candidates (their area
  // can be most of the candidates' and would take the samples from the seen emitters), else all,
  // in equal parts per piece. Empty (area sampling) without pieces.
  std::vector<float> light_weights(const Mesh& mesh, float unobserved_share) const;
};

// singles: one column each, or one per object when by_object; single_init: their starting
// emission (same length, may be empty). groups: one column per group, starting at group_init
// (may be empty). A triangle in both is an error (std::invalid_argument).
SolveColumns make_columns(const Mesh& mesh, const std::vector<uint32_t>& singles, const std::vector<Vec3f>& single_init,
                          bool by_object, const std::vector<UnobservedGroup>& groups,
                          const std::vector<Vec3f>& group_init);

}  // namespace iif::ipt
