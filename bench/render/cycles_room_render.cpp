// Our path tracer on a Cycles benchmark room (bench/cycles/), from its true materials: the
// BRDF-model mismatch between Cycles' Principled BSDF and our GGX (docs/method.md §10;
// docs/benchmark-family.md).
//
//   cycles_room_render --scene DIR --out OUT [--views 0,6,12] [--spp N] [--depth D] [--seed S] [--threads T]
//
// DIR is a room built with constant materials (family.py build ROOM --set flat_materials=1), so
// its raw/materials.json gives every object's base colour, roughness, metallic and specular, and
// every emitting triangle's radiance. The mesh and cameras come from our loader (scene.load_fipt,
// as the pipeline reads the room), so a convention error there shows up as a mismatch here.
// Writes OUT/<view>.exr (our linear HDR) for each view; bench/cycles/brdf_mismatch.py compares
// them with the room's Cycles renders (train/ImageHDR).
#include <tbb/task_arena.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "core/image_io.h"
#include "render/path_tracer.h"
#include "render/ray_scene.h"
#include "scene/fipt_loader.h"

using namespace iif;
namespace fs = std::filesystem;

namespace {

struct TableMaterials final : MaterialSource {
  std::vector<BrdfParams> per_object;
  BrdfParams at(const Vec3f&, uint32_t, int32_t object) const override {
    return per_object[size_t(std::max(object, 0))];
  }
};

Vec3f vec3(const nlohmann::json& j) { return Vec3f(j.at(0).get<float>(), j.at(1).get<float>(), j.at(2).get<float>()); }

[[noreturn]] void fail(const std::string& m) {
  std::fprintf(stderr, "cycles_room_render: %s\n", m.c_str());
  std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_dir, out, views_arg = "0";
  int spp = 256, depth = 13, threads = 0, seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i], v = argv[i + 1];
    if (a == "--scene") scene_dir = v;
    else if (a == "--out") out = v;
    else if (a == "--views") views_arg = v;
    else if (a == "--spp") spp = std::atoi(v.c_str());
    else if (a == "--depth") depth = std::atoi(v.c_str());
    else if (a == "--threads") threads = std::atoi(v.c_str());
    else if (a == "--seed") seed = std::atoi(v.c_str());
    else fail("unknown option " + a);
  }
  if (scene_dir.empty() || out.empty() || spp < 1 || depth < 1)
    fail("usage: cycles_room_render --scene DIR --out OUT [--views 0,6,12] [--spp N] [--depth D] [--seed S] [--threads T]");

  scene::LoadOptions lo;
  lo.load_truth = false;
  scene::LoadReport report;
  std::shared_ptr<Scene> sc = scene::load_fipt(scene_dir, lo, report);
  const Mesh& mesh = sc->mesh;

  const fs::path mat_path = fs::path(scene_dir) / "raw" / "materials.json";
  std::ifstream mf(mat_path);
  if (!mf) fail(mat_path.string() + ": file not found");
  nlohmann::json mj = nlohmann::json::parse(mf, nullptr, false);
  if (mj.is_discarded()) fail(mat_path.string() + ": not JSON");
  TableMaterials mats;
  for (const auto& o : mj.at("objects")) {
    if (o.is_null())
      fail(mat_path.string() + ": an object has a textured material; build the room with --set flat_materials=1");
    // Blender's Specular 0.5 is F0 = 0.04, our specular scale 1 (bench/validation/cycles_compare.py)
    mats.per_object.push_back(BrdfParams{vec3(o.at("base")), o.at("roughness").get<float>(),
                                         o.at("metallic").get<float>(), 2.0f * o.at("specular").get<float>()});
  }
  if (mats.per_object.size() != mesh.num_objects())
    fail(mat_path.string() + ": " + std::to_string(mats.per_object.size()) + " objects, the loaded mesh has " +
         std::to_string(mesh.num_objects()));
  if (size_t(mj.at("triangles").get<int64_t>()) != mesh.triangles.size())
    fail(mat_path.string() + ": triangle count differs from the loaded mesh (degenerate triangles dropped?)");
  Emitters em;
  for (const auto& e : mj.at("emitters"))
    for (const auto& t : e.at("triangles")) {
      em.triangles.push_back(t.get<uint32_t>());
      em.radiance.push_back(vec3(e.at("radiance")));
    }

  RayScene rs(mesh);
  PathTracer pt(rs, mats, em);
  PathTracerOptions opt;
  opt.spp = spp;
  opt.max_depth = depth;
  opt.rr_depth = 3;
  opt.seed = uint64_t(seed);
  fs::create_directories(out);
  tbb::task_arena arena(threads > 0 ? threads : tbb::this_task_arena::max_concurrency());
  std::stringstream ss(views_arg);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    int v = std::atoi(tok.c_str());
    if (v < 0 || size_t(v) >= sc->views.size()) fail("view " + tok + " out of range");
    Image img;
    arena.execute([&] { img = pt.render(sc->views[size_t(v)].camera, opt, v); });
    write_image(fs::path(out) / (sc->views[size_t(v)].name + ".exr"), img);
    std::printf("view %s: %dx%d, %d spp, depth %d\n", sc->views[size_t(v)].name.c_str(), img.width, img.height, spp,
                depth);
  }
  return 0;
}
