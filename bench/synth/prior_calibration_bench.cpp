// Calibration of the prior simulator on an existing synthetic scene (no re-rendering): for
// each view, simulates K candidates from the ground truth (BaseCol, Roughness, Metallic,
// IndexMA) and the HDR image, and prints the albedo PSNR of the raw candidates and after a
// per-object affine fit to the ground truth (the protocol of docs/method.md §11.3, used for the
// paper's ablation table, where raw RGB<->X candidates score 13.11 dB and the aligned parametric
// model ~29.5 dB).
//
// It also fits the per-view mean of the K candidates ("K-mean affine"): the error that is
// left after averaging a view's samples is the part they share (view-level errors, 7a-d in
// synth/priors.h), which a per-view model cannot remove and only a 3D-consistent fusion
// across views can.
//
//   synth_prior_calibration_bench SCENE_DIR [name=value ...]
//   names: K seed and every PriorSimOptions field (prior_option_fields: scale_sigma ... view_sample_jitter);
//   none=1 first switches every effect off; difficulty=easy|medium|hard starts from that rung of
//   PriorSimOptions::preset (later name=value pairs still apply)
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include "core/image_io.h"
#include "synth/calibration.h"
#include "synth/priors.h"
#include "synth/scene_priors.h"

using namespace iif;
using namespace iif::synth;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SCENE_DIR [name=value ...]\n", argv[0]);
    return 2;
  }
  fs::path dir = argv[1];
  PriorSimOptions o;
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    auto eq = a.find('=');
    if (eq == std::string::npos) return 2;
    std::string k = a.substr(0, eq), v = a.substr(eq + 1);
    if (k == "K") o.K = std::atoi(v.c_str());
    else if (k == "seed") o.seed = std::strtoull(v.c_str(), nullptr, 10);
    else if (k == "difficulty") {
      PriorSimOptions z;
      try {
        z = PriorSimOptions::preset(v);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
      }
      z.K = o.K;
      z.seed = o.seed;
      o = z;
    } else if (k == "none") {
      PriorSimOptions z = PriorSimOptions::none();
      z.K = o.K;
      z.seed = o.seed;
      o = z;
    } else if (!set_prior_option(o, k, v)) {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  double raw0 = 0, aff0 = 0, raw_all = 0, aff_all = 0, best_aff = 0, rough_l2 = 0, metal_l2 = 0, kmean_aff = 0;
  int views = 0;
  for (; has_view_truth(dir, views); ++views) {
    const ViewTruthFiles truth = read_view_truth(dir, views);
    const Image& albedo = truth.albedo;
    const Image &rough = truth.roughness, &metal = truth.metallic;
    const std::vector<int32_t>& ids = truth.ids;
    auto cands = simulate_view_priors(truth.view(views), o);
    double best = 0;
    Image kmean(albedo.width, albedo.height, 3, 0.0f);
    for (size_t k = 0; k < cands.size(); ++k) {
      Image a = to_float(cands[k].albedo);
      for (size_t i = 0; i < a.data.size(); ++i) kmean.data[i] += a.data[i] / float(cands.size());
      double raw = psnr8(a, albedo), aff = psnr8(fit_affine_per_object(a, albedo, ids), albedo);
      raw_all += raw / double(cands.size());
      aff_all += aff / double(cands.size());
      best = std::max(best, aff);
      rough_l2 += mse8(to_float(cands[k].roughness), rough) / double(cands.size());
      metal_l2 += mse8(to_float(cands[k].metallic), metal) / double(cands.size());
      if (k == 0) {
        raw0 += raw;
        aff0 += aff;
      }
    }
    best_aff += best;
    kmean_aff += psnr8(fit_affine_per_object(kmean, albedo, ids), albedo);
  }
  if (views == 0) {
    std::fprintf(stderr, "no views under %s/train/BaseCol\n", dir.c_str());
    return 1;
  }
  std::printf(
      "| views | K | raw cand0 | raw mean | affine cand0 | affine mean | affine best-of-K | K-mean affine | rough L2 | "
      "metal L2 |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  std::printf("| %d | %d | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.4f | %.4f |\n", views, o.K, raw0 / views,
              raw_all / views, aff0 / views, aff_all / views, best_aff / views, kmean_aff / views, rough_l2 / views,
              metal_l2 / views);
  return 0;
}
