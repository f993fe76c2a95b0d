// relight.reference_frames — frames another renderer made of the true scene, as a Tensor
// ----------------------------------------------------------------------------------------
// Reads `<folder>/<view>.exr` (linear radiance, the view's resolution) for each view of `views`
// into the [N, H, W, 3] stack relight.compare_input scores. For scenes whose truth is not the
// synthetic generator's (a Blender Cycles room, bench/cycles/): the scene's own renderer writes a
// second, independently seeded render of the evaluation views, and compare_input of those frames
// is the ceiling of rgb_ldr_psnr at that sample count (graphs/rerender_ceiling.json), as
// graphs/rerender_floor.json is for generator scenes. A missing or mis-sized file is an error
// naming it. Fingerprint: names, sizes and mtimes of the files read.
#include <algorithm>
#include <filesystem>

#include "core/image_io.h"
#include "iif/param_binding.h"
#include "iif/registry.h"
#include "iif/values.h"
#include "relight/relight_render.h"
#include "scene/load_common.h"

namespace iif {
namespace {
namespace fs = std::filesystem;

// views is read through selected_views (relight/relight_render.h), as the relight nodes read theirs.
struct ReferenceFramesOptions {
  std::string folder;
  nlohmann::json views = nlohmann::json::array({0});
};

// Each parameter once (iif/param_binding.h): its default is the field's.
const ParamBinder<ReferenceFramesOptions>& reference_frames_params() {
  using O = ReferenceFramesOptions;
  static const auto params = ParamBinder<O>()
                                 .param_string("folder", &O::folder, "folder of <view>.exr files")
                                 .param_json("views", &O::views, "views to read (indices, or \"all\")");
  return params;
}

NodeDef make_reference_frames() {
  NodeSchema s("relight.reference_frames", 1, "frames of the true scene rendered elsewhere (<folder>/<view>.exr), as a Tensor");
  s.input("scene", "Scene", "the cameras the frames were rendered from (names and resolutions)")
      .output("images", "Tensor", "[N, H, W, 3] linear radiance");
  reference_frames_params().declare(s);
  auto fingerprint = [](const nlohmann::json& params) {
    std::vector<fs::path> files;
    std::error_code ec;
    const fs::path dir = params.value("folder", std::string());
    if (fs::is_directory(dir, ec))
      for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().extension() == ".exr") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return scene::fingerprint_files(files);
  };
  NodeDef def{std::move(s), nullptr, fingerprint};
  def.run = [](NodeContext& ctx) {
    auto scene = ctx.require<Scene>("scene");
    const fs::path dir = reference_frames_params().fill(ctx).folder;
    if (dir.empty()) throw NodeError("folder: expected the folder of <view>.exr reference frames");
    auto views = selected_views(ctx, *scene);
    if (views.empty()) throw NodeError("views: no view selected");
    const int W = scene->views[views[0]].camera.width, H = scene->views[views[0]].camera.height;
    std::vector<float> data;
    data.reserve(views.size() * size_t(W) * H * 3);
    for (size_t v : views) {
      const View& view = scene->views[v];
      const fs::path file = dir / (view.name + ".exr");
      if (!fs::exists(file)) throw NodeError("reference frame " + file.string() + " does not exist");
      Image im = read_image(file);
      if (im.width != view.camera.width || im.height != view.camera.height || im.channels < 3)
        throw NodeError(file.string() + ": " + std::to_string(im.width) + "x" + std::to_string(im.height) + "x" +
                        std::to_string(im.channels) + ", expected the view's " + std::to_string(view.camera.width) + "x" +
                        std::to_string(view.camera.height) + " RGB");
      if (view.camera.width != W || view.camera.height != H) throw NodeError("views differ in resolution");
      for (size_t p = 0; p < size_t(W) * H; ++p)
        for (int c = 0; c < 3; ++c) data.push_back(im.data[p * im.channels + c]);
    }
    ctx.output("images", std::make_shared<Tensor>(std::vector<int64_t>{int64_t(views.size()), H, W, 3}, std::move(data)));
  };
  return def;
}

}  // namespace
IIF_REGISTER_NODE(make_reference_frames);
}  // namespace iif
