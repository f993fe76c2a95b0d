// Monte-Carlo noise of the synthetic renders against samples per pixel: renders views of a
// preset at several spp and compares each with a high-spp reference (the same camera, another
// seed), as LDR PSNR through the data set's CRF and exposure. This is how the presets' spp
// were chosen (docs/synthetic-data.md).
//
//   synth_spp_noise_bench [preset=demo] [views=2] [ref_spp=2048] [spp list ...=16 32 64 128 256]
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "render/crf.h"
#include "render/path_tracer.h"
#include "synth/calibration.h"
#include "synth/cameras.h"
#include "synth/dataset.h"

using namespace iif;
using namespace iif::synth;

int main(int argc, char** argv) {
  std::string preset = argc > 1 ? argv[1] : "demo";
  int views = argc > 2 ? std::atoi(argv[2]) : 2;
  int ref_spp = argc > 3 ? std::atoi(argv[3]) : 2048;
  std::vector<int> spps;
  for (int i = 4; i < argc; ++i) spps.push_back(std::atoi(argv[i]));
  if (spps.empty()) spps = {16, 32, 64, 128, 256};
  RoomPreset P = preset_by_name(preset);
  SynthRoom room = make_room(0);
  RayScene rays(room.mesh);
  const CameraPlacementOptions cpo = CameraPlacementOptions::for_preset(P);
  auto cams = place_cameras(room, rays, cpo, mix_seed(0, 1));
  PathTracer pt(rays, *room.materials, room.emitters);
  Crf crf = synthetic_crf();
  std::printf("| spp | LDR PSNR vs %d spp (dB) | HDR rel. RMSE | s per view |\n|---|---|---|---|\n", ref_spp);
  std::vector<Image> refs;
  std::vector<float> exposure;
  for (int v = 0; v < views; ++v) {
    PathTracerOptions o;
    o.spp = ref_spp;
    o.max_depth = P.max_depth;
    o.seed = 12345;
    refs.push_back(pt.render(cams[size_t(v)], o, v));
    // Median-based exposure (close to the data set's auto-exposure).
    std::vector<float> lum;
    for (int y = 0; y < refs.back().height; ++y)
      for (int x = 0; x < refs.back().width; ++x) lum.push_back(luminance(rgb_at(refs.back(), x, y)));
    std::nth_element(lum.begin(), lum.begin() + lum.size() * 9 / 10, lum.end());
    exposure.push_back(0.8f / lum[lum.size() * 9 / 10]);
    write_image("/tmp/iif-spp-ref-" + std::to_string(v) + ".exr", refs.back());
  }
  for (int spp : spps) {
    double psnr = 0, rel = 0, secs = 0;
    for (int v = 0; v < views; ++v) {
      PathTracerOptions o;
      o.spp = spp;
      o.max_depth = P.max_depth;
      o.seed = 7;
      auto t0 = std::chrono::steady_clock::now();
      Image im = pt.render(cams[size_t(v)], o, v);
      secs += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / views;
      psnr += psnr8(synthesize_ldr(im, exposure[size_t(v)], crf), synthesize_ldr(refs[size_t(v)], exposure[size_t(v)], crf)) / views;
      double num = 0, den = 0;
      for (size_t i = 0; i < im.data.size(); ++i) {
        double r = std::min(refs[size_t(v)].data[i], 1.0f / exposure[size_t(v)]);
        double a = std::min(im.data[i], 1.0f / exposure[size_t(v)]);
        num += (a - r) * (a - r);
        den += r * r;
      }
      rel += std::sqrt(num / den) / views;
      write_image("/tmp/iif-spp-" + std::to_string(spp) + "-" + std::to_string(v) + ".exr", im);
    }
    std::printf("| %d | %.2f | %.4f | %.2f |\n", spp, psnr, rel, secs);
  }
  return 0;
}
