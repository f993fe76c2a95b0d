// MaterialField kinds of the aggregation baselines (docs/method.md §11.6 ablation) and of the
// "parametric model only" variant:
//   per_view_maps  — a per-view image per modality (a raw candidate, or the Laplace mixture mean);
//                    query(view) projects the point into that view and reads the nearest pixel.
//                    view = -1: the first view that sees the point (inside the frame and within 2%
//                    of the view's G-buffer depth there), else the first view it projects into.
//   per_object     — one material per object (the mean of every candidate over every view).
//   voxel_mean     — candidates averaged in 3D over a sparse voxel grid (per-texel mean).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fusion/candidates.h"
#include "fusion/material_field.h"
#include "fusion/material_maps.h"
#include "fusion/segments.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif {

class PerViewMapsField final : public MaterialField {
 public:
  std::string label;             // what the maps are, e.g. "raw candidate 0", "parametric"
  std::vector<Camera> cameras;   // one per view
  std::vector<Image> depth;      // per view camera-space z of the pixel's first hit; +inf = none
  MaterialMaps maps;             // a view's maps are empty (0 x 0) where it had no candidates (a bracket)

  // A view with empty maps answers from the others, as a point no requested view covers does.
  void query(int view, const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* out) const override;
  std::string kind() const override { return "per_view_maps"; }
  void serialize(Writer& w) const override;
  static std::shared_ptr<const MaterialField> load(Reader& r);
};

struct ObjectMeans {
  std::vector<MaterialSample> objects;  // indexed by object id
  MaterialSample fallback;              // for object -1 / unknown ids (mean over all objects)
  const MaterialSample& at(int32_t o) const { return (o >= 0 && size_t(o) < objects.size()) ? objects[o] : fallback; }
};

class PerObjectField final : public MaterialField {
 public:
  ObjectMeans means;

  void query(int view, const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* out) const override;
  std::string kind() const override { return "per_object"; }
  void serialize(Writer& w) const override;
  static std::shared_ptr<const MaterialField> load(Reader& r);
};

class VoxelMeanField final : public MaterialField {
 public:
  Vec3f origin;
  float voxel_size = 1;
  std::vector<uint64_t> keys;           // sorted packed (ix, iy, iz), 21 bits each
  std::vector<MaterialSample> values;   // beside keys
  ObjectMeans per_object;               // fallback where no voxel (nor neighbour) holds data

  uint64_t key_of(const Vec3f& p) const;
  void query(int view, const Vec3f* points, const int32_t* objects, size_t n, MaterialSample* out) const override;
  std::string kind() const override { return "voxel_mean"; }
  void serialize(Writer& w) const override;
  static std::shared_ptr<const MaterialField> load(Reader& r);
};

// Camera-space depth of each pixel's first G-buffer sample (+inf on a miss).
std::vector<Image> gbuffer_depths(const Scene& scene, const GBuffers& g);
// A per-view field over `maps` (moved in), seen from the scene's cameras, depths from `g`.
std::shared_ptr<PerViewMapsField> per_view_field(const Scene& scene, const GBuffers& g, std::string label,
                                                 MaterialMaps maps);

// One raw candidate (index k) of every view as maps (scales at the 0.01 floor).
MaterialMaps raw_candidate_maps(const Candidates& c, int k);

// Mean of all candidates over all pixels of each object (ids from the segments).
ObjectMeans per_object_mean(const Candidates& c, const Segments& s, int num_objects);

// Mean of all candidates over every G-buffer sample inside each voxel. voxel_size <= 0: 1/128 of
// the largest extent of the hit points' bounding box.
std::shared_ptr<VoxelMeanField> voxel_mean(const Candidates& c, const Segments& s, const GBuffers& g,
                                           int num_objects, float voxel_size);

}  // namespace iif
