// Makes a synthetic scene and prints what docs/synthetic-data.md reports: wall time per
// stage, coverage (views per object), exposure statistics and the prior-simulator
// calibration (raw and per-object-affine PSNR of candidates against the GT albedo).
//
//   synth_make_scene_bench [preset=demo] [out=/tmp/iif-synth-bench] [seed=0] [spp=0] [threads=0]
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "synth/dataset.h"

int main(int argc, char** argv) {
  std::string preset = argc > 1 ? argv[1] : "demo";
  std::string out = argc > 2 ? argv[2] : "/tmp/iif-synth-bench";
  uint64_t seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 0;
  int spp = argc > 4 ? std::atoi(argv[4]) : 0;
  int threads = argc > 5 ? std::atoi(argv[5]) : 0;
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism,
                         threads > 0 ? size_t(threads) : tbb::this_task_arena::max_concurrency());
  iif::synth::DatasetOptions opt;
  opt.preset = iif::synth::preset_by_name(preset);
  opt.seed = seed;
  opt.priors.seed = seed;
  opt.spp = spp;
  iif::synth::FolderSink sink(out);
  auto rep = iif::synth::generate_dataset(opt, sink);
  std::printf("| preset | views | WxH | spp | threads | total s | render s | truth s | priors s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  std::printf("| %s | %d | %dx%d | %d | %d | %.1f | %.1f | %.1f | %.1f |\n\n", preset.c_str(), rep.views, rep.width,
              rep.height, rep.spp, tbb::this_task_arena::max_concurrency(), rep.seconds_total, rep.seconds_render,
              rep.seconds_truth, rep.seconds_priors);
  std::printf("| objects | min views/object | emitter px saturated | room px well exposed | cand0 PSNR | cand0 affine PSNR | mean cand PSNR |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  std::printf("| %d | %d | %.3f | %.3f | %.2f | %.2f | %.2f |\n\n", rep.objects, rep.min_views_per_object,
              rep.emitter_saturated_fraction, rep.well_exposed_fraction, rep.candidate0_psnr,
              rep.candidate0_affine_psnr, rep.candidate_mean_psnr);
  std::printf("views per object:");
  for (int v : rep.views_per_object) std::printf(" %d", v);
  std::printf("\n");
  return 0;
}
