// Renders a synthetic room into the FIPT / IRIS / IIF scene layout (docs/method.md §1.3) plus the
// simulated single-view priors (docs/method.md §2 layout):
//
//   scene.obj                                  one `o <name>` per object (object id = order)
//   train/transforms.json                      camera_angle_x, frames[i].transform_matrix (FIPT axes)
//   train/Image/{i:03d}_0001.png | .exr        the input images (param `input`: ldr | hdr)
//   train/ImageHDR/{i:03d}_0001.exr            HDR copies when input = ldr
//   train/ImageLDR/{i:03d}_0001.png            LDR copies when input = hdr
//   train/Image/cam/exposure.npy               float32 [N]
//   train/Image/cam/crf.npy                    float32 [3, 1024], ground-truth response
//   train/{BaseCol,Roughness,Metallic,Emit}/{i:03d}_0001.exr   ground truth (sub-pixel average)
//   train/IndexMA/{i:03d}_0001.exr             object id in every channel, -1 = background
//   train/IndexMA/object_ids.txt               line i: the sorted object ids view i contains
//   1_single_view_prediction/<version>/{albedo,roughness,metallic}/{i:03d}_0001_{k:03d}.png
//   synth_report.json                          coverage, calibration and timings
//
// Files go to a FileSink: a folder on disk (streamed view by view) or memory (a FileSet).
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "render/crf.h"
#include "synth/priors.h"
#include "synth/room.h"

namespace iif::synth {

class FileSink {
 public:
  virtual ~FileSink() = default;
  virtual void bytes(const std::string& relative_path, std::vector<unsigned char> data) = 0;
  virtual void image(const std::string& relative_path, const Image& image) = 0;  // .exr / .png by extension
  virtual void image_u8(const std::string& relative_path, const ImageU8& image) = 0;  // .png
};

class FolderSink final : public FileSink {
 public:
  explicit FolderSink(std::filesystem::path root) : root_(std::move(root)) {}
  void bytes(const std::string& rel, std::vector<unsigned char> data) override;
  void image(const std::string& rel, const Image& image) override;
  void image_u8(const std::string& rel, const ImageU8& image) override;

 private:
  std::filesystem::path root_;
};

class MemorySink final : public FileSink {
 public:
  struct File {
    std::string path;
    std::vector<unsigned char> bytes;
  };
  void bytes(const std::string& rel, std::vector<unsigned char> data) override;
  void image(const std::string& rel, const Image& image) override;
  void image_u8(const std::string& rel, const ImageU8& image) override;
  std::vector<File> files;
};

struct DatasetOptions {
  RoomPreset preset = preset_by_name("demo");
  uint64_t seed = 0;
  int spp = 0;                 // 0: the preset's
  int views = 0;               // 0: the preset's
  std::string input = "ldr";   // which images go into train/Image: "ldr" (PNG) or "hdr" (EXR)
  // "coverage": place_cameras (views chosen for object coverage, as different as possible);
  // "orbit": orbit_cameras (a walk around the room, for structure from motion).
  std::string cameras = "coverage";
  // Auto-exposure: the `exposure_percentile` of non-emitter pixel luminance maps to
  // `exposure_target` before the CRF, times a seeded per-view jitter in [1/j, j].
  float exposure_percentile = 0.9f;
  float exposure_target = 0.8f;
  float exposure_jitter = 1.15f;
  bool write_priors = true;
  std::string prior_version = "simulated";
  PriorSimOptions priors;
  // Progress in [0, 1] with a message; cancellation is polled between views.
  std::function<void(double, const std::string&)> progress;
  std::function<bool()> cancelled;
};

// Bumped whenever a preset's output changes (the demo keeps its scene in a folder named after
// it, so a stale scene is never reused). 2: stratified ground-truth maps (RoomPreset::gt_spp);
// 3: truth/emitters.json.
constexpr int kGeneratorVersion = 3;

// Fewer path-traced samples than this make LDR images that are no camera's (a DatasetReport warning).
inline constexpr int kMinLdrSpp = 16;

struct DatasetReport {
  int views = 0, objects = 0, width = 0, height = 0, spp = 0, gt_spp = 0;
  std::string gt_pattern;
  std::vector<int> views_per_object;  // full-resolution coverage (object covers >= 0.2% of a view)
  int min_views_per_object = 0;
  double emitter_saturated_fraction = 0;  // emitter pixels whose LDR max channel >= 0.99
  double well_exposed_fraction = 0;       // non-emitter pixels with LDR luminance in [0.05, 0.95]
  double candidate0_psnr = 0;             // raw candidate 0 vs GT albedo, mean over views (dB)
  double candidate0_affine_psnr = 0;      // after a per-object affine fit to GT (dB)
  double candidate_mean_psnr = 0;         // raw, mean over all K candidates and views
  double seconds_render = 0, seconds_truth = 0, seconds_priors = 0, seconds_total = 0;
  std::vector<std::string> warnings;  // what makes the scene a poor test (in the JSON when any)
  nlohmann::json to_json() const;
};

// The ground-truth camera response written to crf.npy: per channel
// f(x) = (1 + s) x^(1/g) / (1 + s x^(1/g)), g = (2.0, 2.2, 2.4), s = 0.35.
Crf synthetic_crf();

// FIPT transform_matrix of one camera: c2w (OpenCV axes) * diag(-1, -1, 1, 1).
Mat4 fipt_transform(const Camera& camera);
std::string write_obj(const Mesh& mesh);

DatasetReport generate_dataset(const DatasetOptions& options, FileSink& sink);

// Makes preset `preset` with `seed` in `out_dir` (created; existing files are overwritten).
DatasetReport make_scene(const std::string& preset, const std::filesystem::path& out_dir, uint64_t seed = 0,
                         std::function<void(double, const std::string&)> progress = {});

}  // namespace iif::synth
