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

}  // namespace iif::ipt
