// The sub-pixel sampling parameters shared by the nodes that render per-view maps on the fly
// (fusion.render_maps, export.maps, eval.render_metrics' emission maps): one definition of
// the parameter names, defaults and the check, so the nodes cannot drift apart.
#pragma once
#include <memory>
#include <stdexcept>
#include <string>

#include "iif/node.h"
#include "render/gbuffer.h"
#include "render/ray_scene.h"

namespace iif {

// `prefix` names the parameters of a node that has other samples too ("emission_" -> emission_spp);
// `spp` is the node's default sample count (SubpixelSampling's, 64, unless the node measured that
// fewer give the same metrics).
inline NodeSchema& add_subpixel_params(NodeSchema& s, const std::string& prefix = "", int spp = SubpixelSampling{}.spp) {
  const SubpixelSampling d;
  return s.param_int(prefix + "spp", spp, 1, 4096, "sub-pixel samples per pixel (a square for the stratified pattern)")
      .param_enum(prefix + "pattern", to_string(d.pattern), {"stratified", "uniform", "centre"},
                  "where the sub-pixel rays go (stratified: as the synthetic ground truth)");
}

// A NodeError naming the parameter when the stratified pattern is given a sample count that is
// not a square.
inline void require_square_spp(SubpixelPattern pattern, int spp, const std::string& param) {
  if (pattern != SubpixelPattern::Stratified) return;
  try {
    stratified_side(spp);
  } catch (const std::invalid_argument&) {
    throw NodeError("param '" + param + "' = " + std::to_string(spp) +
                    ": the stratified pattern needs a square number of samples (4, 9, 16, 64, ...)");
  }
}

// Reads the parameters of add_subpixel_params; the seed is the node's.
inline SubpixelSampling subpixel_sampling_params(NodeContext& ctx, const std::string& prefix = "") {
  SubpixelSampling s;
  s.spp = int(ctx.param<int64_t>(prefix + "spp"));
  s.pattern = parse_subpixel_pattern(ctx.param<std::string>(prefix + "pattern"));
  s.seed = ctx.seed();
  require_square_spp(s.pattern, s.spp, prefix + "spp");
  return s;
}

// The scene's ray-casting structure, with a node error naming what is wrong.
inline std::unique_ptr<RayScene> ray_scene_for_node(const Mesh& mesh) {
  if (mesh.triangles.empty()) throw NodeError("the scene mesh has no triangles: nothing to ray cast");
  try {
    return std::make_unique<RayScene>(mesh);
  } catch (const std::exception& e) {
    throw NodeError(std::string("cannot build the ray-casting scene: ") + e.what());
  }
}

}  // namespace iif
