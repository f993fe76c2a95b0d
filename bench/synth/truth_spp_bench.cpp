// Monte-Carlo error of the ground-truth material maps against sub-pixel samples: renders the
// truth of a few views of a preset with several (pattern, spp) and compares each with a
// 32 x 32 stratified reference, as albedo PSNR (raw, all pixels) and roughness / metallic MSE.
// This is how the presets' gt_spp was chosen (docs/synthetic-data.md, "Ground-truth sampling"):
// the truth's own noise must sit far below the errors the evaluation measures.
//
//   synth_truth_spp_bench [preset=demo] [views=4]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/rng.h"
#include "synth/cameras.h"
#include "synth/truth.h"

using namespace iif;
using namespace iif::synth;

namespace {

double mse(const Image& a, const Image& b) {
  double s = 0;
  for (size_t i = 0; i < a.data.size(); ++i) s += double(a.data[i] - b.data[i]) * double(a.data[i] - b.data[i]);
  return s / double(a.data.size());
}

}  // namespace

int main(int argc, char** argv) {
  std::string preset = argc > 1 ? argv[1] : "demo";
  int views = argc > 2 ? std::atoi(argv[2]) : 4;
  RoomPreset P = preset_by_name(preset);
  SynthRoom room = make_room(0);
  RayScene rays(room.mesh);
  const CameraPlacementOptions cpo = CameraPlacementOptions::for_preset(P);
  auto cams = place_cameras(room, rays, cpo, mix_seed(0, 1));
  const int step = std::max(1, P.views / views);
  std::vector<ViewTruthMaps> refs;
  for (int v = 0; v < views; ++v)
    refs.push_back(render_truth(room, rays, cams[size_t(v * step)], 1024, SubpixelPattern::Stratified, 999));
  struct Row {
    SubpixelPattern pattern;
    int spp;
  };
  const Row rows[] = {{SubpixelPattern::Uniform, 16},    {SubpixelPattern::Stratified, 16},
                      {SubpixelPattern::Uniform, 64},    {SubpixelPattern::Stratified, 64},
                      {SubpixelPattern::Stratified, 256}, {SubpixelPattern::Centre, 1}};
  std::printf("%s preset, %d views of %dx%d, reference: 32x32 stratified\n\n", preset.c_str(), views, P.width,
              P.height);
  std::printf("| sub-pixel samples | albedo PSNR vs reference (dB) | roughness MSE | metallic MSE | s per view |\n");
  std::printf("|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    double a = 0, ro = 0, me = 0, secs = 0;
    for (int v = 0; v < views; ++v) {
      auto t0 = std::chrono::steady_clock::now();
      ViewTruthMaps t = render_truth(room, rays, cams[size_t(v * step)], r.spp, r.pattern, 7);
      secs += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      a += -10.0 * std::log10(std::max(mse(t.albedo, refs[size_t(v)].albedo), 1e-12));
      ro += mse(t.roughness, refs[size_t(v)].roughness);
      me += mse(t.metallic, refs[size_t(v)].metallic);
    }
    std::printf("| %s %d | %.2f | %.2e | %.2e | %.3f |\n", to_string(r.pattern), r.spp, a / views, ro / views,
                me / views, secs / views);
  }
  return 0;
}
