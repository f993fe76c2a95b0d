// Scene loading throughput: writes a FIPT/IIF-layout scene of N views at W x H (HDR EXR input,
// IndexMA and the four ground-truth folders, or LDR PNG + exposure.npy), then times
// scene::load_fipt and prints a table (ms per view, MB/s of decoded pixels).
//
//   scene_load_bench [--views N] [--width W] [--height H] [--repeat R]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "scene/fipt_fixture.h"
#include "scene/fipt_loader.h"

using namespace iif;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  int views = 32, width = 160, height = 120, repeat = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i];
    int v = std::atoi(argv[i + 1]);
    if (a == "--views") views = v;
    else if (a == "--width") width = v;
    else if (a == "--height") height = v;
    else if (a == "--repeat") repeat = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::printf("| input | views | W x H | truth + IndexMA | best load (ms) | ms / view | decoded MB/s |\n|---|---|---|---|---|---|---|\n");
  for (bool ldr : {false, true}) {
    scene::testing::FiptFixture fx(std::string("bench_") + (ldr ? "ldr" : "hdr"));
    fx.width = width;
    fx.height = height;
    fx.views = views;
    fx.ldr = ldr;
    fx.write_all();
    double best = 1e30;
    size_t floats = 0;
    for (int r = 0; r < repeat; ++r) {
      scene::LoadReport rep;
      auto t0 = std::chrono::steady_clock::now();
      auto s = scene::load_fipt(fx.root, {}, rep);
      double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      best = std::min(best, ms);
      floats = 0;
      for (const View& v : s->views)
        floats += v.image.data.size() + v.truth.albedo.data.size() + v.truth.roughness.data.size() +
                  v.truth.metallic.data.size() + v.truth.emission.data.size() + v.object_index.size();
    }
    std::printf("| %s | %d | %d x %d | yes | %.1f | %.2f | %.1f |\n", ldr ? "LDR png" : "HDR exr", views, width,
                height, best, best / views, double(floats) * 4.0 / 1e6 / (best / 1e3));
  }
  return 0;
}
