#include "scene/fipt_loader.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "io/npy.h"
#include "scene/mesh_load.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace iif::scene {
namespace {

npy::Array read_npy(const fs::path& p, LoadReport& report) {
  try {
    npy::Array a = npy::read(p);
    report.files.push_back(p);
    return a;
  } catch (const npy::NpyError& e) {
    throw LoadError(e.what());
  }
}

// Number of files in `dir` named NNN_0001<ext> (the view images of this layout).
size_t count_view_files(const fs::path& dir, const std::string& ext) {
  static const std::regex kName(R"(\d{3,}_0001)");
  size_t n = 0;
  std::error_code ec;
  for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec))
    if (it->is_regular_file(ec) && it->path().extension() == ext && std::regex_match(it->path().stem().string(), kName))
      ++n;
  return n;
}

// The truth / IndexMA file of a view: .exr, or .png when only that exists.
fs::path view_file(const fs::path& dir, const std::string& name) {
  fs::path exr = dir / (name + ".exr"), png = dir / (name + ".png");
  std::error_code ec;
  return !fs::exists(exr, ec) && fs::exists(png, ec) ? png : exr;
}

// The folder of the input images. The published layout keeps them in train/Image/ (.exr or
// .png); scenes that carry both (our generator's LDR scenes, bench/cycles/) keep the HDR
// renders beside the PNGs in train/ImageHDR/, which `images: hdr` reads when Image/ has none.
fs::path input_image_dir(const fs::path& train, ImageKind kind) {
  const fs::path image = train / "Image", hdr = train / "ImageHDR";
  const std::string first = fipt_view_name(0) + ".exr";
  std::error_code ec;
  if (kind == ImageKind::Hdr && !fs::exists(image / first, ec) && fs::exists(hdr / first, ec)) return hdr;
  return image;
}

}  // namespace

std::string fipt_view_name(size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%03zu_0001", i);
  return buf;
}

std::vector<fs::path> fipt_input_files(const fs::path& root) {
  std::vector<fs::path> files{root / "scene.obj", root / "train" / "transforms.json"};
  for (const char* d : {"Image", "ImageHDR", "IndexMA", "BaseCol", "Roughness", "Metallic", "Emit"})
    for (auto& f : files_under(root / "train" / d)) files.push_back(f);
  return files;
}

std::shared_ptr<Scene> load_fipt(const fs::path& root, const LoadOptions& opt, LoadReport& report,
                                 const ProgressFn& progress) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) fail(root, "scene folder not found");
  if (opt.scale_down < 1) fail(root, "scale_down must be >= 1");
  const fs::path train = root / "train";
  const fs::path image_dir = input_image_dir(train, opt.images);
  const fs::path tf_path = train / "transforms.json";

  // Cameras.
  json tf = read_json(tf_path, report);
  if (!tf.is_object() || !tf.contains("camera_angle_x") || !tf["camera_angle_x"].is_number())
    fail(tf_path, "missing number 'camera_angle_x'");
  double angle = tf["camera_angle_x"].get<double>();
  if (!std::isfinite(angle) || angle <= 0 || angle >= kPi)
    fail(tf_path, "camera_angle_x = " + std::to_string(angle) + " is not in (0, pi)");
  if (!tf.contains("frames") || !tf["frames"].is_array() || tf["frames"].empty())
    fail(tf_path, "missing or empty 'frames' array");
  const json& frames = tf["frames"];
  const size_t n_frames = frames.size();

  // Which images: HDR .exr or LDR .png.
  bool ldr;
  fs::path first_exr = image_dir / (fipt_view_name(0) + ".exr"), first_png = image_dir / (fipt_view_name(0) + ".png");
  if (opt.images == ImageKind::Hdr) ldr = false;
  else if (opt.images == ImageKind::Ldr) ldr = true;
  else if (fs::exists(first_exr, ec)) ldr = false;
  else if (fs::exists(first_png, ec)) ldr = true;
  else fail(first_exr, "file not found (nor " + first_png.filename().string() + "): no input images");
  const std::string ext = ldr ? ".png" : ".exr";
  size_t n_images = count_view_files(image_dir, ext);
  if (n_images != n_frames)
    fail(image_dir, "frame count mismatch: " + std::to_string(n_images) + " " + ext + " images, but " +
                        tf_path.string() + " has " + std::to_string(n_frames) + " frames");

  // Exposures (LDR) and the ground-truth response.
  std::vector<float> exposure(n_frames, 1.0f);
  const fs::path exp_path = train / "Image" / "cam" / "exposure.npy";
  if (ldr) {
    if (fs::exists(exp_path, ec)) {
      npy::Array a = read_npy(exp_path, report);
      bool ok = (a.shape.size() == 1) || (a.shape.size() == 2 && a.shape[1] == 1);
      if (!ok) fail(exp_path, "shape " + a.shape_string() + ", expected (" + std::to_string(n_frames) + ",)");
      if (size_t(a.shape[0]) != n_frames)
        fail(exp_path, "frame count mismatch: " + std::to_string(a.shape[0]) + " exposures, but " + tf_path.string() +
                           " has " + std::to_string(n_frames) + " frames");
      exposure = a.as_float();
      for (size_t i = 0; i < n_frames; ++i)
        if (!std::isfinite(exposure[i]) || exposure[i] <= 0)
          fail(exp_path, "exposure of frame " + std::to_string(i) + " is " + std::to_string(exposure[i]) +
                             " (must be finite and > 0)");
    } else {
      report.warn(exp_path.string() + ": not found; every LDR view gets exposure 1");
    }
  }

  auto scene = std::make_shared<Scene>();
  scene->root = root;
  scene->ldr = ldr;
  const fs::path crf_path = train / "Image" / "cam" / "crf.npy";
  if (opt.load_truth && fs::exists(crf_path, ec)) {
    npy::Array a = read_npy(crf_path, report);
    if (a.shape.size() != 2 || a.shape[0] != 3 || a.shape[1] < 2)
      fail(crf_path, "shape " + a.shape_string() + ", expected (3, 1024)");
    auto v = a.as_float();
    size_t k = size_t(a.shape[1]);
    for (int c = 0; c < 3; ++c) {
      scene->truth_crf.curve[c].assign(v.begin() + c * k, v.begin() + (c + 1) * k);
      for (size_t i = 0; i < k; ++i) {
        float x = scene->truth_crf.curve[c][i];
        if (!std::isfinite(x)) fail(crf_path, "non-finite CRF value at [" + std::to_string(c) + ", " + std::to_string(i) + "]");
        if (i && x < scene->truth_crf.curve[c][i - 1] - 1e-6f) {
          report.warn(crf_path.string() + ": CRF channel " + std::to_string(c) + " is not monotone");
          break;
        }
      }
    }
  }

  // Mesh.
  scene->mesh = load_obj_mesh(root / "scene.obj", opt.object_from, report);
  const size_t n_objects = scene->mesh.num_objects();

  // Optional per-view folders.
  const fs::path index_dir = train / "IndexMA";
  const bool have_index = fs::is_directory(index_dir, ec);
  struct TruthFolder {
    const char* name;
    int channels;
    Image ViewTruth::*field;
  };
  const TruthFolder truth_folders[] = {{"BaseCol", 3, &ViewTruth::albedo},
                                       {"Roughness", 1, &ViewTruth::roughness},
                                       {"Metallic", 1, &ViewTruth::metallic},
                                       {"Emit", 3, &ViewTruth::emission}};
  bool have_truth[4] = {false, false, false, false};
  if (opt.load_truth)
    for (int t = 0; t < 4; ++t) have_truth[t] = fs::is_directory(train / truth_folders[t].name, ec);

  const size_t n_views = opt.max_views > 0 ? std::min(n_frames, size_t(opt.max_views)) : n_frames;
  const float tol = opt.pose_tolerance;
  scene->views.resize(n_views);
  // Poses first, in frame order (cheap; their errors come before any image's).
  std::vector<Mat4> c2w_file(n_views);
  for (size_t i = 0; i < n_views; ++i) {
    const std::string what = "frame " + std::to_string(i);
    const json& fr = frames[i];
    if (!fr.is_object() || !fr.contains("transform_matrix")) fail(tf_path, what + ": missing 'transform_matrix'");
    c2w_file[i] = matrix_from_json(fr["transform_matrix"], tf_path, what);
    check_pose(c2w_file[i], tol, tf_path, what);
  }

  // Views in parallel, each with its own report, merged in view order afterwards. View 0 goes
  // alone first: every other view must have its resolution.
  std::vector<LoadReport> view_reports(n_views);
  int W0 = 0, H0 = 0;
  const fs::path img0 = image_dir / (fipt_view_name(0) + ext);
  auto load_view = [&](size_t i) {
    LoadReport& rep = view_reports[i];
    View& view = scene->views[i];
    view.name = fipt_view_name(i);
    const fs::path img_path = image_dir / (view.name + ext);
    view.image = read_image_checked(img_path, 3, opt.nan_policy, rep);
    const int W = view.image.width, H = view.image.height;
    if (i == 0) {
      W0 = W;
      H0 = H;
    } else {
      check_resolution(img_path, W, H, W0, H0, img0.string());
    }
    if (W < opt.scale_down || H < opt.scale_down)
      fail(img_path, "image " + std::to_string(W) + "x" + std::to_string(H) + " is smaller than scale_down");

    Camera cam;
    cam.width = W;
    cam.height = H;
    cam.fx = cam.fy = float(0.5 * W / std::tan(0.5 * angle));
    cam.cx = 0.5f * W;
    cam.cy = 0.5f * H;
    cam.c2w = fipt_to_opencv(c2w_file[i]);
    view.exposure = exposure[i];

    if (have_index) {
      fs::path p = view_file(index_dir, view.name);
      IdMap m = read_id_map(p, rep);
      check_resolution(p, m.width, m.height, W, H, img_path.string());
      view.object_index = to_object_index(m, opt.index_offset, n_objects, p);
    }
    for (int t = 0; t < 4; ++t) {
      if (!have_truth[t]) continue;
      fs::path p = view_file(train / truth_folders[t].name, view.name);
      Image im = read_image_checked(p, truth_folders[t].channels, opt.nan_policy, rep);
      check_resolution(p, im.width, im.height, W, H, img_path.string());
      view.truth.*truth_folders[t].field = std::move(im);
    }

    if (opt.scale_down > 1) {
      const int s = opt.scale_down;
      view.image = downsample_box(view.image, s);
      view.object_index = downsample_ids(view.object_index, W, H, s);
      for (int t = 0; t < 4; ++t) view.truth.*truth_folders[t].field = downsample_box(view.truth.*truth_folders[t].field, s);
      cam = downsample_camera(cam, s);
    }
    view.camera = cam;
  };
  load_view(0);
  if (progress) progress(1.0 / double(n_views));
  parallel_views(1, n_views, load_view, progress);
  for (auto& r : view_reports) {
    report.files.insert(report.files.end(), r.files.begin(), r.files.end());
    report.warnings.insert(report.warnings.end(), r.warnings.begin(), r.warnings.end());
    report.sanitized_values += r.sanitized_values;
  }

  // object_ids.txt: validated against the mesh; it is informational (the maps are authoritative).
  const fs::path ids_path = index_dir / "object_ids.txt";
  if (have_index && fs::exists(ids_path, ec)) {
    std::ifstream in(ids_path);
    if (!in) fail(ids_path, "cannot open for reading");
    report.files.push_back(ids_path);
    std::string line;
    size_t lines = 0;
    while (std::getline(in, line)) {
      for (char& c : line)
        if (c == ',' || c == '[' || c == ']' || c == '\t' || c == '\r') c = ' ';
      std::istringstream ls(line);
      std::string tok;
      bool any = false;
      while (ls >> tok) {
        any = true;
        char* end = nullptr;
        long long v = std::strtoll(tok.c_str(), &end, 10);
        if (*end != '\0') fail(ids_path, "line " + std::to_string(lines + 1) + ": '" + tok + "' is not an integer");
        long long o = v - opt.index_offset;
        if (o >= (long long)n_objects)
          fail(ids_path, "line " + std::to_string(lines + 1) + ": object id out of range: " + std::to_string(v) +
                             ", but the mesh has " + std::to_string(n_objects) + " objects");
      }
      if (any || !line.empty()) ++lines;
    }
    if (lines != n_frames)
      report.warn(ids_path.string() + ": " + std::to_string(lines) + " lines, but there are " +
                  std::to_string(n_frames) + " frames");
  }

  validate_scene(*scene, root);
  return scene;
}

}  // namespace iif::scene
