// The COLMAP pose study's two C++ steps (bench/scene/colmap_pose_study.sh runs the whole study):
//
//   colmap_pose_study prepare OUT [--preset demo] [--views N] [--width W] [--height H]
//                                 [--spp S] [--gt-spp G] [--seed K] [--cameras orbit|coverage]
//                                 [--clamp RADIANCE] [--sfm-photos albedo|ldr]
//     renders a synthetic room (LDR input, with the HDR beside it) into OUT/fipt, then writes
//       OUT/exact/          the COLMAP layout with the exact poses (PINHOLE), HDR images,
//                           scene.obj, ground_truth/, the candidates and truth/emitters.json
//       OUT/photos/<view>.png   the images COLMAP's feature extraction sees: by default the true
//                           albedo (gamma 2.2, 8 bit), since SIFT on our path-traced LDR at
//                           affordable spp finds mostly noise (docs/results.md, "Poses from
//                           COLMAP"); --sfm-photos ldr gives it the pipeline's LDR input
//       OUT/ref_images.txt  "<view>.png X Y Z" per view: the true camera centres, for
//                           colmap model_aligner
//   colmap_pose_study compare EXACT_SPARSE OTHER_SPARSE
//     pose error of a model against the exact one, image by image (by name): rotation angle of
//     R_exact R_otherᵀ in degrees, camera-centre distance in cm (the synthetic room is in
//     metres), and the other model's intrinsics; one JSON object on stdout.
//   colmap_pose_study load DIR
//     loads DIR through scene.load's layout recognition; prints layout, views, objects and the
//     loader's warnings as JSON (the SfM test checks a COLMAP folder loads).
//   colmap_pose_study photos FIPT_DIR OUT
//     an LDR scene written as a camera leaves it: OUT is a COLMAP folder with the exact poses,
//     JPEG images whose EXIF holds each view's exposure (ColmapExportOptions::exif_jpeg), the
//     ground truth, truth/emitters.json, and the candidates of the views that are no exposure
//     bracket (scene/brackets.h: nobody runs a single-view predictor on a frame six stops short),
//     hard-linked. The main graph then has to find the exposures and the brackets itself.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <string>

#include "core/image_io.h"
#include "scene/brackets.h"
#include "scene/colmap_export.h"
#include "scene/colmap_model.h"
#include "scene/fipt_loader.h"
#include "scene/scene_layout.h"
#include "synth/dataset.h"

namespace fs = std::filesystem;
using namespace iif;

namespace {

int prepare(const fs::path& out, const std::map<std::string, std::string>& args) {
  auto arg = [&](const std::string& k, int def) { return args.count(k) ? std::stoi(args.at(k)) : def; };
  synth::DatasetOptions d;
  d.preset = synth::preset_by_name(args.count("--preset") ? args.at("--preset") : "demo");
  d.preset.views = arg("--views", d.preset.views);
  d.preset.width = arg("--width", d.preset.width);
  d.preset.height = arg("--height", d.preset.height);
  d.preset.spp = arg("--spp", d.preset.spp);
  d.preset.gt_spp = arg("--gt-spp", d.preset.gt_spp);
  d.seed = uint64_t(arg("--seed", 0));
  d.input = "ldr";
  d.cameras = args.count("--cameras") ? args.at("--cameras") : "orbit";
  if (args.count("--clamp")) d.preset.clamp_radiance = std::stof(args.at("--clamp"));
  fs::create_directories(out / "fipt");
  synth::FolderSink sink(out / "fipt");
  synth::DatasetReport rep = synth::generate_dataset(d, sink);
  std::cerr << "rendered " << rep.views << " views " << rep.width << "x" << rep.height << "\n";

  scene::LoadOptions hdr;
  hdr.images = scene::ImageKind::Hdr;  // train/ImageHDR: the study compares poses, not exposures
  scene::LoadReport lr;
  auto s = scene::load_fipt(out / "fipt", hdr, lr);
  scene::write_colmap_folder(*s, out / "exact");
  for (const char* dir : {"1_single_view_prediction", "truth"})
    fs::copy(out / "fipt" / dir, out / "exact" / dir, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  const std::string photos = args.count("--sfm-photos") ? args.at("--sfm-photos") : "albedo";
  if (photos != "albedo" && photos != "ldr") throw std::runtime_error("--sfm-photos must be albedo or ldr");
  fs::create_directories(out / "photos");
  std::FILE* ref = std::fopen((out / "ref_images.txt").c_str(), "w");
  if (!ref) throw std::runtime_error((out / "ref_images.txt").string() + ": cannot write");
  for (const View& v : s->views) {
    if (photos == "ldr") {
      fs::copy_file(out / "fipt" / "train" / "Image" / (v.name + ".png"), out / "photos" / (v.name + ".png"),
                    fs::copy_options::overwrite_existing);
    } else {
      Image a = v.truth.albedo;
      for (float& x : a.data) x = std::pow(std::clamp(x, 0.0f, 1.0f), 1.0f / 2.2f);
      write_image(out / "photos" / (v.name + ".png"), a);
    }
    Vec3f c = v.camera.c2w.translation();
    std::fprintf(ref, "%s.png %.9g %.9g %.9g\n", v.name.c_str(), c.x, c.y, c.z);
  }
  std::fclose(ref);
  return 0;
}

// Rotation matrix (world-to-camera) of a COLMAP image, row-major.
std::array<double, 9> rotation(const scene::ColmapImage& im) {
  Mat4 c2w = scene::colmap_cam_to_world(im.qvec, im.tvec);
  std::array<double, 9> r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i * 3 + j] = c2w(j, i);
  return r;
}

int compare(const fs::path& exact_dir, const fs::path& other_dir) {
  scene::LoadReport rep;
  scene::ColmapModel a = scene::read_colmap_model(exact_dir, rep), b = scene::read_colmap_model(other_dir, rep);
  std::map<std::string, const scene::ColmapImage*> by_name;
  for (const auto& im : a.images) by_name[fs::path(im.name).stem().string()] = &im;
  std::vector<double> rot, trans;
  nlohmann::json per_image = nlohmann::json::object();
  for (const auto& im : b.images) {
    auto it = by_name.find(fs::path(im.name).stem().string());
    if (it == by_name.end()) continue;
    auto ra = rotation(*it->second), rb = rotation(im);
    // trace(Ra Rbᵀ) = 1 + 2 cos(angle)
    double tr = 0;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) tr += ra[i * 3 + k] * rb[i * 3 + k];
    double angle = std::acos(std::clamp((tr - 1) / 2, -1.0, 1.0)) * 180.0 / M_PI;
    Vec3f ca = scene::colmap_cam_to_world(it->second->qvec, it->second->tvec).translation();
    Vec3f cb = scene::colmap_cam_to_world(im.qvec, im.tvec).translation();
    double cm = 100.0 * double(length(ca - cb));
    rot.push_back(angle);
    trans.push_back(cm);
    per_image[im.name] = {{"rotation_deg", angle}, {"translation_cm", cm}};
  }
  auto stats = [](std::vector<double> v) {
    if (v.empty()) return nlohmann::json();
    std::sort(v.begin(), v.end());
    double mean = 0;
    for (double x : v) mean += x / double(v.size());
    return nlohmann::json{{"mean", mean}, {"median", v[v.size() / 2]}, {"max", v.back()}};
  };
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& c : b.cameras)
    cams.push_back({{"id", c.id}, {"model", scene::colmap_model_name(c.model)}, {"width", c.width},
                    {"height", c.height}, {"params", c.params}});
  nlohmann::json j{{"images_exact", a.images.size()}, {"images_registered", rot.size()},
                   {"rotation_deg", stats(rot)}, {"translation_cm", stats(trans)}, {"cameras", cams},
                   {"exact_camera", a.cameras.empty() ? nlohmann::json() : nlohmann::json(a.cameras[0].params)},
                   {"points", b.points.size()}, {"per_image", per_image}};
  std::cout << j.dump(2) << "\n";
  return 0;
}

int load(const fs::path& dir) {
  scene::LoadReport rep;
  scene::SceneLayout layout = scene::detect_layout(dir, {});
  auto s = scene::load_scene(dir, layout, {}, rep);
  nlohmann::json j{{"layout", scene::layout_name(layout)}, {"views", s->views.size()},
                   {"objects", s->mesh.num_objects()}, {"has_truth", s->has_truth()}, {"warnings", rep.warnings}};
  std::cout << j.dump(2) << "\n";
  return 0;
}

}  // namespace

// See the header: `photos`.
int photos(const fs::path& fipt, const fs::path& out) {
  scene::LoadReport lr;
  auto s = scene::load_fipt(fipt, {}, lr);
  if (!s->ldr) throw std::runtime_error(fipt.string() + ": not an LDR scene");
  scene::ColmapExportOptions eo;
  eo.exif_jpeg = true;
  scene::write_colmap_folder(*s, out, eo);
  if (fs::exists(fipt / "truth"))
    fs::copy(fipt / "truth", out / "truth", fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  const std::vector<uint8_t> brackets = bracket_views(*s);
  std::set<std::string> bracket_names;
  for (size_t v = 0; v < brackets.size(); ++v)
    if (brackets[v]) bracket_names.insert(s->views[v].name);
  size_t linked = 0;
  const fs::path pred = fipt / "1_single_view_prediction";
  for (const auto& e : fs::recursive_directory_iterator(pred)) {
    if (!e.is_regular_file()) continue;
    const std::string file = e.path().filename().string();  // <view>_<k>.png
    if (bracket_names.count(file.substr(0, file.rfind('_')))) continue;
    const fs::path to = out / fs::relative(e.path(), fipt);
    fs::create_directories(to.parent_path());
    fs::remove(to);
    fs::create_hard_link(e.path(), to);
    ++linked;
  }
  std::cerr << "wrote " << s->views.size() << " views (" << bracket_names.size() << " exposure brackets, no candidates) and "
            << linked << " candidate files to " << out << "\n";
  return 0;
}

int main(int argc, char** argv) {
  try {
    if (argc >= 3 && std::string(argv[1]) == "prepare") {
      std::map<std::string, std::string> args;
      for (int i = 3; i + 1 < argc; i += 2) args[argv[i]] = argv[i + 1];
      return prepare(argv[2], args);
    }
    if (argc == 4 && std::string(argv[1]) == "compare") return compare(argv[2], argv[3]);
    if (argc == 3 && std::string(argv[1]) == "load") return load(argv[2]);
    if (argc == 4 && std::string(argv[1]) == "photos") return photos(argv[2], argv[3]);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "usage: colmap_pose_study prepare OUT [--preset P --views N --width W --height H --spp S --gt-spp G --seed K]\n"
               "       colmap_pose_study compare EXACT_SPARSE OTHER_SPARSE\n"
               "       colmap_pose_study load DIR\n"
               "       colmap_pose_study photos FIPT_DIR OUT\n";
  return 2;
}
