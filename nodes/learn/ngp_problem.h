// The NGP trainer's problem (learn/ngp_trainer.h) from a scene's inputs, as fusion.ngp_match
// builds it: the training pixels, the scene cube and the ray sampler.
//
// Training pixels: every pixel whose pixel-centre G-buffer hit is valid and finite and whose
// segment index is in [0, S); the scene cube spans their hits' coordinates (SceneCube::from_bounds).
// Rays: jittered (one ray through the pixel's camera at the requested sub-pixel position, cast
// through the mesh with Embree; the hit carries its triangle's object id), or the pixel-centre
// G-buffer hits (the request's sub-pixel position is ignored).
#pragma once
#include <memory>

#include "fusion/candidates.h"
#include "fusion/segments.h"
#include "learn/ngp_trainer.h"
#include "render/gbuffer.h"
#include "render/ray_scene.h"
#include "scene/scene.h"

namespace iif {

struct NgpRayOptions {
  bool jittered = true;      // false: the pixel-centre G-buffer hits
  bool check_object = true;  // false: no segment object, so a ray hitting another object is kept
};

// The problem and the ray scene its jittered sampler casts through (null for centre rays). The
// problem points into the inputs it was made from (segments, candidates, the scene's cameras and
// mesh, the G-buffers): they must outlive it. Moving keeps the sampler valid.
struct NgpSceneProblem {
  NgpProblem problem;
  std::unique_ptr<RayScene> rays;
};

// Throws std::invalid_argument when the inputs disagree on the number of views or a view's
// resolution (the messages name the numbers), or when the mesh is empty with jittered rays.
NgpSceneProblem make_ngp_problem(const Scene& scene, const GBuffers& gbuffers, const Candidates& candidates,
                                 const Segments& segments, const NgpRayOptions& options);

// The two samplers, on their own. Both keep references to their arguments.
// Jittered: rays through scene.views[view].camera at (u, v), intersected in parallel chunks.
RaySampler jittered_ray_sampler(const Scene& scene, const RayScene& rays);
// Centre: the G-buffer's first sample of the requested pixel.
RaySampler gbuffer_ray_sampler(const GBuffers& gbuffers);

}  // namespace iif
