// `iif scene make --preset NAME --out DIR [--seed S] ...`: the shortcut for graphs/make_scene.json.
// Calls the synthetic data set's C++ API directly and streams the files to DIR view by view
// (so the large preset never has to fit in memory), printing progress to stderr.
#include <unistd.h>

#include <cstdio>
#include <string>

#include "cmd_scene_priors.h"
#include "command.h"
#include "synth/dataset.h"

namespace iif::cli {
namespace {

int scene_main(const std::vector<std::string>& argv) {
  if (!argv.empty() && argv[0] == "priors") {
    return scene_priors_main(std::vector<std::string>(argv.begin() + 1, argv.end()));
  }
  auto p = parse_args(argv, {"--no-priors", "--quiet"},
                      {"--preset", "--out", "--seed", "--spp", "--views", "--input", "--K", "--prior-version"});
  if (p.positionals.size() != 1 || p.positionals[0] != "make") throw UsageError("expected `make` or `priors`");
  auto out = p.value("--out");
  if (!out) throw UsageError("--out DIR is required");
  synth::DatasetOptions opt;
  try {
    opt.preset = synth::preset_by_name(p.value("--preset").value_or("demo"));
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--preset: ") + e.what());
  }
  if (auto s = p.value("--seed")) {
    int seed = parse_int("--seed", *s);
    if (seed < 0) throw UsageError("--seed: expected an integer >= 0");
    opt.seed = uint64_t(seed);
  }
  opt.priors.seed = opt.seed;
  if (auto s = p.value("--spp")) opt.spp = parse_int("--spp", *s);
  if (auto s = p.value("--views")) opt.views = parse_int("--views", *s);
  if (auto s = p.value("--K")) opt.priors.K = parse_int("--K", *s);
  if (opt.spp < 0 || opt.views < 0 || opt.priors.K < 1) throw UsageError("--spp, --views >= 0 and --K >= 1 expected");
  opt.input = p.value("--input").value_or("ldr");
  if (opt.input != "ldr" && opt.input != "hdr") throw UsageError("--input: expected ldr or hdr");
  opt.prior_version = p.value("--prior-version").value_or("simulated");
  opt.write_priors = !p.has("--no-priors");

  const bool quiet = p.has("--quiet");
  const bool tty = isatty(fileno(stderr)) != 0;
  opt.progress = [&](double f, const std::string& msg) {
    if (quiet) return;
    std::fprintf(stderr, tty ? "\r\033[K[%3.0f%%] %s" : "[%3.0f%%] %s\n", 100.0 * f, msg.c_str());
    std::fflush(stderr);
  };
  std::filesystem::create_directories(*out);
  synth::FolderSink sink(*out);
  synth::DatasetReport r = synth::generate_dataset(opt, sink);
  if (!quiet && tty) std::fprintf(stderr, "\n");
  std::printf("scene %s (preset %s, seed %llu): %d views %dx%d, %d objects, %d spp\n", out->c_str(),
              opt.preset.name.c_str(), static_cast<unsigned long long>(opt.seed), r.views, r.width, r.height,
              r.objects, r.spp);
  std::printf("coverage: every object in >= %d views; emitter pixels saturated %.1f%%, room pixels well exposed "
              "%.1f%%\n",
              r.min_views_per_object, 100 * r.emitter_saturated_fraction, 100 * r.well_exposed_fraction);
  if (opt.write_priors)
    std::printf("priors: candidate 0 albedo PSNR %.2f dB raw, %.2f dB after a per-object affine fit\n",
                r.candidate0_psnr, r.candidate0_affine_psnr);
  std::printf("time: %.1f s (render %.1f, ground truth %.1f, priors %.1f)\n", r.seconds_total, r.seconds_render,
              r.seconds_truth, r.seconds_priors);
  for (const std::string& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return kExitOk;
}

}  // namespace
}  // namespace iif::cli

IIF_CLI_COMMAND("scene", "make synthetic scenes (tiny, demo, large)",
                "usage: iif scene make --out DIR [--preset tiny|demo|large] [--seed S] [--spp N] [--views N]\n"
                "                      [--input ldr|hdr] [--K N] [--prior-version NAME] [--no-priors] [--quiet]\n"
                "       iif scene priors --scene DIR --version NAME [--K N] [--seed S] [--ideal | --per-sample-defaults] [--set N=V]...\n"
                "                      (a new prior version for an existing scene; `iif scene priors` lists its options)\n\n"
                "Renders a procedural indoor room into the FIPT/IRIS/IIF layout (scene.obj, train/transforms.json,\n"
                "LDR PNGs + HDR EXRs, exposure.npy, crf.npy, BaseCol/Roughness/Metallic/Emit/IndexMA ground truth)\n"
                "with K simulated single-view priors per view under 1_single_view_prediction/<version>/.\n"
                "Same output as `iif run graphs/make_scene.json --out DIR`. Presets: tiny (4 views 64x48, seconds),\n"
                "demo (32 views 160x120, ~1-2 min on 2 cores), large (200 views 640x320, for scale benchmarks).\n"
                "See docs/synthetic-data.md.",
                iif::cli::scene_main);
