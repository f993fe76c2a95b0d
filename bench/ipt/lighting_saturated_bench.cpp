// ipt.lighting on degenerate input (issue 13): the `tiny` synthetic scene with every LDR pixel
// set to white, which kept the per-triangle solve inside nnls_normal_equations for more than
// 10 min on one core (the clean scene runs the whole graph in ~75 s). Times the node, with its
// default parameters, on
//   clean       the scene as made (and "clean METHOD": unobserved_emitters false)
//   saturated   every pixel white: detection flags every seen triangle, the node groups the
//               unknowns by object and warns that the input is saturated
//   per-triangle  saturated, grouping off (max_emitter_unknowns huge): what stalled before, now
//               ended by the solve's time cap (solve_seconds, argument 2, default 30)
// Inputs besides the scene: G-buffers and the surface light field as the graph makes them, and
// a constant grey material field (the fused field only changes the numbers, not the work).
//
// Usage: ipt_lighting_saturated_bench [scene folder | "tiny"] [solve_seconds=30]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "fusion/material_field.h"
#include "iif/testing.h"
#include "ipt/values.h"
#include "ipt/constant_field_testing.h"
#include "render/gbuffer.h"
#include "scene/fipt_loader.h"
#include "synth/dataset.h"

using namespace iif;
namespace fs = std::filesystem;

namespace {

void run_case(const char* name, const fs::path& root, bool white, const nlohmann::json& params) {
  scene::LoadReport report;
  std::shared_ptr<Scene> scene = scene::load_fipt(root, scene::LoadOptions{}, report);
  if (white)
    for (auto& v : scene->views) std::fill(v.image.data.begin(), v.image.data.end(), 1.0f);
  auto g = testing::run_node(testing::builtin_node("render.gbuffer"), {}, {{"scene", scene}});
  auto gb = g.outputs.at("gbuffers");
  auto slf = testing::run_node(testing::builtin_node("ipt.surface_light_field"), {}, {{"scene", scene}, {"gbuffers", gb}});
  auto t0 = std::chrono::steady_clock::now();
  auto run = testing::run_node(testing::builtin_node("ipt.lighting"), params,
                               {{"scene", scene}, {"gbuffers", gb}, {"slf", slf.outputs.at("slf")},
                                {"materials", std::make_shared<ipt::test_support::ConstantField>(ipt::test_support::constant_sample(Vec3f(0.5f), 0.8f, 0.0f))}});
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto m = [&](const char* k) { return run.metrics.count(k) ? run.metrics.at(k) : -1.0; };
  std::printf("%-13s %8.2f s  detected %6.0f  kept %6.0f  grouped %.0f  converged %.0f  sweeps %8.0f  saturated %.2f  "
              "solve %.2f s  transport %.2f s  unobserved %.0f of %.0f (power %.3g)\n",
              name, s, m("emitters_detected"), m("emitters_kept"), m("emitters_grouped_by_object"), m("solve_converged"),
              m("nnls_sweeps"), m("saturated_fraction"), m("seconds_solve"), m("seconds_transport"),
              m("unobserved_kept"), m("unobserved_candidates"), m("unobserved_power"));
  for (const auto& l : run.log)
    if (l.rfind("warning", 0) == 0) std::printf("    %s\n", l.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  std::string arg = argc > 1 ? argv[1] : "tiny";
  const double cap = argc > 2 ? std::atof(argv[2]) : 30.0;
  fs::path root = arg;
  fs::path made;
  if (arg == "tiny") {
    made = fs::temp_directory_path() / ("iif_lighting_bench_" + std::to_string(::getpid()));
    synth::make_scene("tiny", made, 0);
    root = made;
  }
  run_case("clean", root, false, nlohmann::json::object());
  run_case("clean METHOD", root, false, {{"unobserved_emitters", false}});
  run_case("saturated", root, true, nlohmann::json::object());
  run_case("per-triangle", root, true, {{"max_emitter_unknowns", 1 << 24}, {"max_emitter_pixel_fraction", 1.0}, {"solve_seconds", cap}});
  if (!made.empty()) fs::remove_all(made);
  return 0;
}
