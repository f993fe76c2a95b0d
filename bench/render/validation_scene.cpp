// Writes the Cycles validation scene (bench/validation/cycles_compare.py) and our render of it.
//
//   render_validation_scene --out DIR [--materials diffuse|glossy] [--width W] [--height H]
//                           [--spp N] [--depth D] [--threads T] [--seed S] [--image NAME.exr]
//
// DIR/scene.json: vertices, triangles, per-triangle object id, per-object material (albedo,
// roughness, metallic, specular scale), emitter triangles and radiance, camera (OpenCV
// convention, c2w row-major), background, spp and depth; DIR/NAME (default iif.exr): our linear
// HDR render; DIR/NAME.timing.json: seconds of PathTracer::render (scene build excluded), samples/s.
#include <tbb/task_arena.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/image_io.h"
#include "render/path_tracer.h"
#include "render/test_meshes.h"

using namespace iif;

namespace {

struct TableMaterials final : MaterialSource {
  std::vector<BrdfParams> per_object;
  BrdfParams at(const Vec3f&, uint32_t, int32_t object) const override {
    return per_object[size_t(std::max(object, 0)) % per_object.size()];
  }
};

// The room itself is pure Lambert (Cycles: Diffuse BSDF), so that the comparison isolates the GGX
// lobes of the furniture (Cycles: Principled GGX); Principled's diffuse is Disney's, not Lambert.
BrdfParams glossy_material(int object) {
  if (object == 0) return BrdfParams{Vec3f(0.7f, 0.65f, 0.6f), 1.0f, 0.0f, 0.0f};
  switch (object % 4) {
    case 0: return BrdfParams{Vec3f(0.7f, 0.65f, 0.6f), 0.6f, 0.0f};
    case 1: return BrdfParams{Vec3f(0.8f), 0.5f, 0.0f};
    case 2: return BrdfParams{Vec3f(0.9f, 0.6f, 0.3f), 0.25f, 1.0f};
    default: return BrdfParams{Vec3f(0.2f, 0.3f, 0.6f), 0.3f, 0.0f};
  }
}

BrdfParams diffuse_material(int object) {
  static const Vec3f colours[4] = {{0.7f, 0.65f, 0.6f}, {0.8f, 0.8f, 0.8f}, {0.6f, 0.3f, 0.2f}, {0.2f, 0.4f, 0.6f}};
  return BrdfParams{colours[object % 4], 1.0f, 0.0f, 0.0f};
}

nlohmann::json vec(const Vec3f& v) { return {v.x, v.y, v.z}; }

}  // namespace

int main(int argc, char** argv) {
  std::string out, materials = "glossy", image = "iif.exr";
  int W = 160, H = 120, spp = 64, depth = 5, threads = 0, seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i], v = argv[i + 1];
    if (a == "--out") out = v;
    else if (a == "--materials") materials = v;
    else if (a == "--width") W = std::atoi(v.c_str());
    else if (a == "--height") H = std::atoi(v.c_str());
    else if (a == "--spp") spp = std::atoi(v.c_str());
    else if (a == "--depth") depth = std::atoi(v.c_str());
    else if (a == "--threads") threads = std::atoi(v.c_str());
    else if (a == "--seed") seed = std::atoi(v.c_str());
    else if (a == "--image") image = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (out.empty() || (materials != "glossy" && materials != "diffuse")) {
    std::fprintf(stderr, "usage: render_validation_scene --out DIR [--materials diffuse|glossy] ...\n");
    return 2;
  }
  std::filesystem::create_directories(out);
  Mesh mesh = test_meshes::make_room(16);
  RayScene rs(mesh);
  Emitters em;
  em.triangles = {12, 13};  // the ceiling panel (object 1)
  em.radiance = {Vec3f(15.0f), Vec3f(15.0f)};
  TableMaterials mats;
  for (size_t o = 0; o < mesh.num_objects(); ++o)
    mats.per_object.push_back(materials == "glossy" ? glossy_material(int(o)) : diffuse_material(int(o)));
  PathTracer pt(rs, mats, em);
  // From a top corner of the room, looking across it and down at the furniture.
  Camera cam = test_meshes::look_at({-2.8f, -1.1f, -3.8f}, {0.8f, 0.9f, 1.5f}, {0, -1, 0}, W, H, 1.4f);

  PathTracerOptions opt;
  opt.spp = spp;
  opt.max_depth = depth;
  opt.rr_depth = 3;
  opt.seed = uint64_t(seed);
  int nthreads = threads > 0 ? threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(nthreads);
  Image img;
  auto t0 = std::chrono::steady_clock::now();
  arena.execute([&] { img = pt.render(cam, opt); });
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_image(std::filesystem::path(out) / image, img);

  nlohmann::json j;
  j["vertices"] = nlohmann::json::array();
  for (const auto& p : mesh.positions) j["vertices"].push_back(vec(p));
  j["triangles"] = mesh.triangles;
  j["object_of_triangle"] = mesh.object_id;
  j["materials_kind"] = materials;
  for (const auto& m : mats.per_object)
    j["materials"].push_back({{"albedo", vec(m.albedo)}, {"roughness", m.roughness}, {"metallic", m.metallic},
                              {"specular", m.specular}});
  for (size_t e = 0; e < em.triangles.size(); ++e)
    j["emitters"].push_back({{"triangle", em.triangles[e]}, {"radiance", vec(em.radiance[e])}});
  j["camera"] = {{"width", W}, {"height", H}, {"fx", cam.fx}, {"fy", cam.fy}, {"cx", cam.cx}, {"cy", cam.cy},
                 {"c2w", cam.c2w.m}};
  j["background"] = vec(opt.background);
  j["spp"] = spp;
  j["max_depth"] = depth;
  j["threads"] = nthreads;
  std::ofstream(std::filesystem::path(out) / "scene.json") << j.dump(1);
  nlohmann::json t{{"seconds", seconds}, {"samples_per_second", double(W) * H * spp / seconds}, {"threads", nthreads}};
  std::ofstream(std::filesystem::path(out) / (image + ".timing.json")) << t.dump(1);
  std::printf("iif: %dx%d, %d spp, depth %d, %d threads: %.3f s, %.3f Msamples/s\n", W, H, spp, depth, nthreads,
              seconds, double(W) * H * spp / seconds / 1e6);
  return 0;
}
