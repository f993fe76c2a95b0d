// `iif scene priors --scene DIR --version NAME [--under REL] [--K N] [--seed S] [--ideal | --per-sample-defaults |
// --difficulty easy|medium|hard] [--set N=V]...`:
// writes a new simulated prior version into an EXISTING synthetic scene from its ground-truth
// maps and HDR images (synth::write_scene_priors), so trying another simulator setting needs no
// re-rendering. Reached through `iif scene priors ...` (cmd_scene.cpp forwards to it).
#include "cmd_scene_priors.h"

#include <cstdio>
#include <stdexcept>
#include <string>

#include "synth/scene_priors.h"

namespace iif::cli {

const char* const kScenePriorsUsage =
    "usage: iif scene priors --scene DIR --version NAME [--under REL] [--K N] [--seed S]\n"
    "                        [--ideal | --per-sample-defaults | --difficulty easy|medium|hard] [--set NAME=VALUE]...\n\n"
    "Writes simulated single-view priors as DIR/1_single_view_prediction/NAME/{albedo,roughness,metallic}/\n"
    "(--under train: DIR/train/1_single_view_prediction/NAME/, where the published IIF pipeline writes them)\n"
    "from the scene's ground truth (train/BaseCol, Roughness, Metallic, IndexMA, Emit) and HDR images,\n"
    "without re-rendering, plus NAME/prior_options.json (the options and calibration PSNRs). Starts from\n"
    "the simulator defaults (--ideal: every effect off, the quantised ground truth; --per-sample-defaults:\n"
    "the defaults before the view-level errors, every error independent per sample; --difficulty: a rung\n"
    "of the ladder, easy = the defaults, medium / hard add errors outside the per-object affine model);\n"
    "--set changes one\n"
    "PriorSimOptions field (scale_sigma, shading_max, view_scale_sigma, highlight_bake, detail_sigma,\n"
    "warp_px, view_tint_sigma, view_sample_jitter, material_scale_sigma, colour_shading, bleed_px,\n"
    "tone_sigma, lowfreq_sigma, gloss_metal_confusion, ...; the synth.make_scene params without `prior_`).\n"
    "--seed defaults to the scene's seed from synth_report.json (0 when absent). Pick the version in a\n"
    "graph with --set candidates.version=NAME. See docs/synthetic-data.md.\n";

int scene_priors_main(const std::vector<std::string>& argv) {
  auto p = parse_args(argv, {"--ideal", "--per-sample-defaults", "--quiet"},
                      {"--scene", "--version", "--under", "--K", "--seed", "--set", "--difficulty"});
  if (!p.positionals.empty()) throw UsageError("unexpected argument '" + p.positionals[0] + "'");
  auto scene = p.value("--scene");
  auto version = p.value("--version");
  if (!scene || !version) throw UsageError(std::string("--scene DIR and --version NAME are required\n") + kScenePriorsUsage);
  const auto difficulty = p.value("--difficulty");
  if (int(p.has("--ideal")) + int(p.has("--per-sample-defaults")) + int(bool(difficulty)) > 1)
    throw UsageError("--ideal, --per-sample-defaults and --difficulty exclude each other");
  synth::PriorSimOptions o;
  if (p.has("--ideal")) o = synth::PriorSimOptions::none();
  else if (p.has("--per-sample-defaults")) o = synth::PriorSimOptions::per_sample_defaults();
  else if (difficulty) {
    try {
      o = synth::PriorSimOptions::preset(*difficulty);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--difficulty: ") + e.what());
    }
  }
  o.seed = 0;
  std::filesystem::path report = std::filesystem::path(*scene) / "synth_report.json";
  if (std::filesystem::exists(report)) {
    std::FILE* f = std::fopen(report.c_str(), "rb");
    std::string text;
    if (f) {
      char buf[4096];
      size_t n;
      while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
      std::fclose(f);
    }
    auto j = nlohmann::json::parse(text, nullptr, false);
    if (!j.is_discarded() && j.contains("seed") && j["seed"].is_number_unsigned()) o.seed = j["seed"].get<uint64_t>();
  }
  if (auto s = p.value("--seed")) {
    int seed = parse_int("--seed", *s);
    if (seed < 0) throw UsageError("--seed: expected an integer >= 0");
    o.seed = uint64_t(seed);
  }
  if (auto s = p.value("--K")) o.K = parse_int("--K", *s);
  if (o.K < 1) throw UsageError("--K: expected >= 1");
  for (const std::string& kv : p.values("--set")) {
    auto eq = kv.find('=');
    if (eq == std::string::npos) throw UsageError("--set: expected NAME=VALUE, got '" + kv + "'");
    std::string name = kv.substr(0, eq);
    if (name.rfind("prior_", 0) == 0) name = name.substr(6);
    try {
      if (!synth::set_prior_option(o, name, kv.substr(eq + 1)))
        throw UsageError("--set: unknown prior option '" + name + "' (see iif scene priors --help)");
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--set: ") + e.what());
    }
  }
  const bool quiet = p.has("--quiet");
  const std::string under = p.value("--under").value_or("");
  synth::ScenePriorsReport r;
  try {
    r = synth::write_scene_priors(
        *scene, *version, o,
        [&](double f, const std::string& m) {
          if (!quiet) std::fprintf(stderr, "[%3.0f%%] %s\n", 100 * f, m.c_str());
        },
        under);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--under / --version: ") + e.what());
  }
  const std::string where = under.empty() ? *scene : (std::filesystem::path(*scene) / under).string();
  std::printf("priors %s/1_single_view_prediction/%s: %d views x K = %d; candidate 0 albedo PSNR %.2f dB raw, "
              "%.2f dB after a per-object affine fit (mean over candidates raw %.2f dB)\n",
              where.c_str(), version->c_str(), r.views, r.K, r.candidate0_psnr, r.candidate0_affine_psnr,
              r.candidate_mean_psnr);
  return kExitOk;
}

}  // namespace iif::cli
