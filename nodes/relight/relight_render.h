// The relight renderer shared by the relight nodes: edits applied to a mesh + emitters, the
// path tracer over the edited mesh with a given MaterialSource (added lights are black),
// rendered from a list of training cameras, and the frames packed into one Tensor [N, H, W, 3].
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "iif/node.h"
#include "iif/values.h"
#include "relight/emitter_edit.h"
#include "render/path_tracer.h"
#include "scene/scene.h"

namespace iif {

// The views named by a JSON array of indices (empty = all). Indices past the scene's last view
// are dropped (listed in *dropped); throws NodeError for negative ones or when none is left.
std::vector<size_t> select_views(const nlohmann::json& views, const Scene& scene,
                                 std::vector<std::string>* dropped = nullptr);
// The node's "views" parameter through select_views, with a warning per dropped view.
std::vector<size_t> selected_views(NodeContext& ctx, const Scene& scene);

// Frame i of an [N, H, W, 3] stack as an image.
Image frame_of(const Tensor& frames, int64_t i);

struct RelightFrames {
  std::shared_ptr<Tensor> images;  // [N, H, W, 3] linear radiance
  std::vector<FileSet::File> files;
};

// Renders `views` of `scene` after `edits`, materials from `materials` (indexed by the scene
// mesh's triangles), emitters `emitters`. Files: <prefix>/<view>.exr and .png (exposure applied).
RelightFrames render_relit(const Scene& scene, const std::vector<size_t>& views, const MaterialSource& materials,
                           const Emitters& emitters, const std::vector<EmitterEdit>& edits,
                           const PathTracerOptions& options, const std::string& prefix, NodeContext* ctx);

// The node parameters every relight node shares (edits, views, spp, max_depth).
NodeSchema& relight_params(NodeSchema& s);
PathTracerOptions relight_options(const NodeContext& ctx);

}  // namespace iif
