// Writing simulated single-view priors (synth/priors.h) into the published layout,
//   <scene>/1_single_view_prediction/<version>/{albedo,roughness,metallic}/{view:03d}_0001_{k:03d}.png
// either while a scene is generated (generate_dataset calls write_view_priors per view) or
// afterwards into an EXISTING scene from its ground-truth maps and HDR images
// (write_scene_priors, `iif scene priors`), so a new simulator version needs no re-rendering.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "synth/dataset.h"
#include "synth/priors.h"

namespace iif::synth {

// One view's inputs to the simulator.
struct ViewPriorTruth {
  int view = 0;
  const Image* hdr = nullptr;  // linear radiance (the shading proxy is derived from it)
  const Image* albedo = nullptr;
  const Image* roughness = nullptr;  // 1 channel
  const Image* metallic = nullptr;   // 1 channel
  const std::vector<int32_t>* ids = nullptr;
  const std::vector<uint8_t>* emitter = nullptr;  // pixels left out of the shading proxy
};

// Candidate-0 calibration scores of one view (docs/method.md §11.3 protocol, synth/calibration.h).
struct ViewPriorScores {
  double candidate0_psnr = 0, candidate0_affine_psnr = 0, candidate_mean_psnr = 0;
};

// The view's K candidates: the shading proxy from its HDR (shading_from_hdr, radius 2, emitters
// left out; with colour_shading > 0 also shading_chroma_from_hdr), then simulate_priors.
std::vector<PriorCandidate> simulate_view_priors(const ViewPriorTruth& truth, const PriorSimOptions& options);

// Simulates the view's K candidates and writes them under `prior_root`
// ("1_single_view_prediction/<version>/") through `sink`.
ViewPriorScores write_view_priors(const ViewPriorTruth& truth, const PriorSimOptions& options,
                                  const std::string& prior_root, FileSink& sink);

// The ground truth of view `v` of a scene on disk (train/BaseCol, Roughness, Metallic,
// IndexMA, Emit and the HDR from train/ImageHDR or train/Image). The emitter mask is Emit > 0
// (the generator uses the pixel-centre hit instead; they differ only on emitter borders).
struct ViewTruthFiles {
  Image hdr, albedo, roughness, metallic;
  std::vector<int32_t> ids;
  std::vector<uint8_t> emitter;
  ViewPriorTruth view(int v) const;
};
bool has_view_truth(const std::filesystem::path& scene_dir, int v);
ViewTruthFiles read_view_truth(const std::filesystem::path& scene_dir, int v);  // throws when missing

struct ScenePriorsReport {
  int views = 0, K = 0;
  double candidate0_psnr = 0, candidate0_affine_psnr = 0, candidate_mean_psnr = 0;  // mean over views
  nlohmann::json to_json() const;
};

// Every PriorSimOptions field by name (with K and seed), as recorded next to the candidates.
nlohmann::json prior_options_json(const PriorSimOptions& options);

// Writes prior version `version` into the existing scene `scene_dir` (every view that has
// ground truth), plus 1_single_view_prediction/<version>/prior_options.json (the options and
// the calibration scores). Existing files of that version are overwritten. `under`: a relative
// folder of the scene to write 1_single_view_prediction/ into instead of the scene's root;
// "train" gives the published IIF pipeline's layout, <scene>/train/1_single_view_prediction/
// (absolute paths and `..` are refused: the candidates stay inside the scene).
ScenePriorsReport write_scene_priors(const std::filesystem::path& scene_dir, const std::string& version,
                                     const PriorSimOptions& options,
                                     const std::function<void(double, const std::string&)>& progress = {},
                                     const std::string& under = {});

}  // namespace iif::synth
