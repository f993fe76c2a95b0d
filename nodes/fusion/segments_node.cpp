// fusion.segments — (view, object) segments (docs/method.md §1.1: s = (v, o))
// -----------------------------------------------------------------------------------------
// Per-pixel object id from the scene's per-view segmentation (View::object_index, e.g. the
// IndexMA maps) when present, else from the G-buffer (pixel-centre hit; with several jittered
// samples the most frequent object). Segments are numbered view-major, objects ascending;
// the alignment transforms and assignment logits are indexed by them. With `candidates`
// connected, a view that has none (an exposure bracket, fusion.import_candidates) gets no
// segments and an empty pixel map, so that no stage of the fusion reads it.
#include "fusion/candidates.h"
#include "fusion/segment_builder.h"
#include "iif/registry.h"

namespace iif {
namespace {

NodeDef make_segments() {
  NodeSchema s("fusion.segments", 2, "per-(view, object) segments and the per-pixel segment index");
  s.input("scene", "Scene")
      .optional_input("gbuffers", "GBuffers", "object ids where the scene has no segmentation maps")
      .optional_input("candidates", "Candidates", "views without candidates (exposure brackets) get no segments")
      .output("segments", "Segments");
  NodeDef def{std::move(s), nullptr, nullptr};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    auto g = ctx.input_as<GBuffers>("gbuffers");
    auto c = ctx.input_as<Candidates>("candidates");
    if (g && g->views.size() != scene->views.size())
      throw NodeError("gbuffers hold " + std::to_string(g->views.size()) + " views, the scene " +
                      std::to_string(scene->views.size()));
    if (c && c->views.size() != scene->views.size())
      throw NodeError("candidates hold " + std::to_string(c->views.size()) + " views, the scene " +
                      std::to_string(scene->views.size()));
    std::vector<std::vector<int32_t>> objects;
    size_t without = 0;
    try {
      for (size_t v = 0; v < scene->views.size(); ++v) {
        if (c && !c->has_view(v)) {
          objects.emplace_back();  // no candidates: no segments, an empty pixel map
          ++without;
          continue;
        }
        objects.push_back(pixel_objects(scene->views[v], g ? &g->views[v] : nullptr));
      }
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
    auto seg = std::make_shared<Segments>(build_segments(objects));
    ctx.metric("segments", double(seg->size()));
    if (c) ctx.metric("views_without_candidates", double(without));
    ctx.output("segments", seg);
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_segments);
}  // namespace iif
