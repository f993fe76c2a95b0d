// Small helpers shared by the ipt.* node recipes (not part of the library API).
#pragma once
#include <string>

#include "iif/node.h"
#include "ipt/values.h"
#include "render/gbuffer.h"
#include "scene/scene.h"

namespace iif::ipt {

inline void check_gbuffers(const Scene& scene, const GBuffers& g, NodeContext& ctx) {
  if (g.views.size() != scene.views.size())
    throw NodeError("gbuffers hold " + std::to_string(g.views.size()) + " views, the scene " +
                    std::to_string(scene.views.size()) + " (connect render.gbuffer fed by the same scene)");
  for (size_t v = 0; v < g.views.size(); ++v) {
    const auto& im = scene.views[v].image;
    if (im.width != g.views[v].width || im.height != g.views[v].height)
      throw NodeError("view " + scene.views[v].name + ": image is " + std::to_string(im.width) + "x" +
                      std::to_string(im.height) + ", its G-buffer " + std::to_string(g.views[v].width) + "x" +
                      std::to_string(g.views[v].height));
    if (g.views[v].spp != 1) {
      ctx.warn("gbuffers have " + std::to_string(g.views[v].spp) +
               " samples per pixel; the inverse path tracing uses sample 0 (set render.gbuffer spp = 1, jitter = false "
               "for pixel-centre hits)");
      break;
    }
  }
}

// The camera response to read LDR pixels with: the connected one, else the gamma guess; HDR: identity.
inline MonotoneCrf response_for(const Scene& scene, const CameraResponse* input, double gamma) {
  if (!scene.ldr) return MonotoneCrf();
  if (input) return input->crf;
  return MonotoneCrf::gamma(float(gamma));
}

// graphs/iif.json runs surface light field, lighting, cache and fit twice; the first pass
// (`pass: "camera_response"`) exists only to fit the camera response the final pass reads the
// LDR through. HDR input needs no response, so there that pass skips (the report gives the
// reason) and its nodes output empty values that nothing reads.
inline NodeSchema& add_pass_param(NodeSchema& s) {
  return s.param_enum("pass", "final", {"final", "camera_response"},
                      "camera_response: the first pass of a two-pass graph, skipped for HDR input");
}
inline constexpr const char* kCameraResponsePassSkipped =
    "HDR input: the camera-response pass is not needed (the final pass reads the HDR radiance directly)";
inline bool skip_camera_response_pass(NodeContext& ctx, const Scene& scene) {
  if (scene.ldr || ctx.param<std::string>("pass") != "camera_response") return false;
  ctx.skip(kCameraResponsePassSkipped);
  return true;
}

}  // namespace iif::ipt
