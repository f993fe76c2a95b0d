// The transport cache of ipt.transport_cache (docs/method.md §7) built from a scene, as a plain
// function: training pixels -> the "no specular levels" skip of the objects diffuse in the base
// field -> the emitters' reflected light -> integrate_cache (ipt/transport_cache.h) -> optional
// denoise. The node file reads its parameters into TransportCacheBuildOptions (and bakes the
// alternation's path materials) and publishes the TransportCacheBuild; unit tests call
// build_transport_cache directly. What each option does: the node's parameters
// (ipt/transport_cache_node.cpp).
#pragma once
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fusion/material_field.h"
#include "ipt/surface_light_field.h"
#include "ipt/transport_cache.h"
#include "ipt/values.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif::ipt {

// Defaults are the node's parameter defaults: ipt.transport_cache declares its parameters from
// these fields (iif/param_binding.h), so they are written here only.
struct TransportCacheBuildOptions {
  CacheOptions sampling;     // diffuse_spp, the roughness levels and their samples, the seed
  size_t max_pixels = 65536;  // training pixels (ipt/training_pixels.h); 0 = all
  int pixel_stride = 1;
  int reflection_samples = 256;  // with materials: the emitters' reflected light; 0 = Le only
  bool skip_diffuse = true;      // with materials: objects diffuse in it get the roughness-1 level only
  double diffuse_roughness = 0.9, diffuse_metallic = 0.05;
  bool denoise = true;
  int denoise_radius = 2;
  int path_depth = 5;            // with path materials (PathContinuation)
  float path_roughness = 0.6f;
  // Also keep the emitters' part of D, S0, S1 (TransportCache::emitter_data; twice the cache's
  // memory), which ipt.parameter_fit's emitter_tint needs.
  bool emitter_part = false;
  // Optional hooks: progress with a message, and a cancellation check that throws to abort.
  std::function<void(double, const std::string&)> progress;
  std::function<void()> check_cancelled;
};

// What the node publishes.
struct TransportCacheBuild {
  std::shared_ptr<TransportCache> cache = std::make_shared<TransportCache>();
  // pixels, rays, path_rays (with path materials), seconds_trace (wall clock), rays_per_second
  // (wall clock), diffuse_objects, specular_objects, rays_saved_diffuse_skip.
  std::map<std::string, double> metrics;
  std::vector<std::string> log;  // infos, in order
};

// materials (optional): the base field, for the diffuse skip and the emitters' reflection.
// path_materials (optional): the alternation's fitted materials (e.g. fusion/baked_materials.h):
// Li is path-traced on through glossy surfaces with them.
TransportCacheBuild build_transport_cache(const Scene& scene, const GBuffers& gbuffers, const SurfaceLightField& slf,
                                          const EmitterSet& emitters, const MaterialField* materials,
                                          const MaterialSource* path_materials,
                                          const TransportCacheBuildOptions& options);

}  // namespace iif::ipt
