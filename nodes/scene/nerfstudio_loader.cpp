#include "scene/nerfstudio_loader.h"

#include <algorithm>
#include <cmath>

#include "scene/mesh_load.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace iif::scene {
namespace {

const char* const kTransformsCandidates[] = {"transforms.json", "nerfstudio/transforms.json",
                                             "dslr/nerfstudio/transforms.json"};
const char* const kMeshCandidates[] = {"scans/scene.ply", "scans/mesh_aligned_0.05.ply", "scene.ply", "mesh.ply",
                                       "scene.obj"};

std::string lower_ext(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

// A camera field from the frame, else the top level; required.
double intrinsic(const json& top, const json& frame, const char* key, const fs::path& file, const std::string& what) {
  const json* v = nullptr;
  if (frame.contains(key)) v = &frame[key];
  else if (top.contains(key)) v = &top[key];
  if (!v) fail(file, what + ": missing '" + key + "' (neither in the frame nor at the top level)");
  if (!v->is_number()) fail(file, what + ": '" + key + "' is not a number");
  double d = v->get<double>();
  if (!std::isfinite(d)) fail(file, what + ": '" + key + "' is not finite");
  return d;
}

fs::path image_path(const fs::path& root, const fs::path& tf_path, const LoadOptions& opt, const std::string& file_path) {
  fs::path rel(file_path);
  if (rel.is_absolute()) return rel;
  return opt.images_dir.empty() ? tf_path.parent_path() / rel : root / opt.images_dir / rel;
}

fs::path segmentation_file(const fs::path& dir, const fs::path& image) {
  std::error_code ec;
  for (const char* ext : {".png", ".exr", ".tif", ".tiff"}) {
    fs::path p = dir / (image.stem().string() + ext);
    if (fs::exists(p, ec)) return p;
  }
  return dir / (image.stem().string() + ".png");
}

}  // namespace

fs::path nerfstudio_transforms_path(const fs::path& root, const LoadOptions& opt) {
  if (!opt.transforms.empty()) return root / opt.transforms;
  std::error_code ec;
  for (const char* c : kTransformsCandidates)
    if (fs::exists(root / c, ec)) return root / c;
  return {};
}

fs::path nerfstudio_mesh_path(const fs::path& root, const LoadOptions& opt) {
  if (!opt.mesh.empty()) return root / opt.mesh;
  std::error_code ec;
  for (const char* c : kMeshCandidates)
    if (fs::exists(root / c, ec)) return root / c;
  return {};
}

std::vector<fs::path> nerfstudio_input_files(const fs::path& root, const LoadOptions& opt) {
  std::vector<fs::path> files;
  fs::path tf = nerfstudio_transforms_path(root, opt), mesh = nerfstudio_mesh_path(root, opt);
  files.push_back(tf.empty() ? root / "transforms.json" : tf);
  files.push_back(mesh.empty() ? root / "scans/scene.ply" : mesh);
  try {
    LoadReport scratch;
    json j = read_json(files[0], scratch);
    if (j.contains("frames") && j["frames"].is_array())
      for (const json& fr : j["frames"])
        if (fr.is_object() && fr.contains("file_path") && fr["file_path"].is_string())
          files.push_back(image_path(root, files[0], opt, fr["file_path"].get<std::string>()));
  } catch (const std::exception&) {
    // The loader reports the problem; the fingerprint just hashes what exists.
  }
  if (!opt.segmentation.empty())
    for (auto& f : files_under(root / opt.segmentation)) files.push_back(f);
  return files;
}

std::shared_ptr<Scene> load_nerfstudio(const fs::path& root, const LoadOptions& opt, LoadReport& report,
                                       const ProgressFn& progress) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) fail(root, "scene folder not found");
  if (opt.scale_down < 1) fail(root, "scale_down must be >= 1");
  fs::path tf_path = nerfstudio_transforms_path(root, opt);
  if (tf_path.empty()) fail(root / "transforms.json", "file not found (nor nerfstudio/ or dslr/nerfstudio/transforms.json)");
  json tf = read_json(tf_path, report);
  if (!tf.is_object() || !tf.contains("frames") || !tf["frames"].is_array() || tf["frames"].empty())
    fail(tf_path, "missing or empty 'frames' array");
  if (tf.contains("camera_model") && tf["camera_model"].is_string()) {
    std::string model = tf["camera_model"].get<std::string>();
    if (model != "OPENCV" && model != "PINHOLE" && model != "SIMPLE_PINHOLE")
      fail(tf_path, "camera_model '" + model + "' is not a pinhole model (undistort the images first)");
  }

  fs::path mesh_path = nerfstudio_mesh_path(root, opt);
  if (mesh_path.empty()) fail(root / "scans/scene.ply", "file not found (set the 'mesh' parameter)");
  auto scene = std::make_shared<Scene>();
  scene->root = root;
  scene->mesh = lower_ext(mesh_path) == ".obj" ? load_obj_mesh(mesh_path, opt.object_from, report)
                                                : load_ply_mesh(mesh_path, opt.face_property, report);
  const size_t n_objects = scene->mesh.num_objects();
  const fs::path seg_dir = opt.segmentation.empty() ? fs::path() : root / opt.segmentation;
  if (!seg_dir.empty() && !fs::is_directory(seg_dir, ec)) fail(seg_dir, "segmentation folder not found");

  const json& frames = tf["frames"];
  std::vector<size_t> use;
  size_t bad = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const json& fr = frames[i];
    if (fr.is_object() && fr.contains("is_bad") && fr["is_bad"].is_boolean() && fr["is_bad"].get<bool>()) {
      ++bad;
      continue;
    }
    use.push_back(i);
  }
  if (bad) report.warn(tf_path.string() + ": skipped " + std::to_string(bad) + " frames marked is_bad");
  if (opt.max_views > 0 && use.size() > size_t(opt.max_views)) use.resize(size_t(opt.max_views));
  if (use.empty()) fail(tf_path, "no usable frames");

  // Pass 1, in frame order: poses, intrinsics, paths, kinds (cheap; errors in frame order).
  bool distortion_warned = false;
  size_t without_exposure = 0;
  int kind = -1;  // 0 HDR, 1 LDR
  struct Pending {
    Camera cam;
    fs::path image;
    float exposure = 1;
  };
  std::vector<Pending> pending(use.size());
  for (size_t n = 0; n < use.size(); ++n) {
    const size_t i = use[n];
    const json& fr = frames[i];
    const std::string what = "frame " + std::to_string(i);
    if (!fr.is_object() || !fr.contains("file_path") || !fr["file_path"].is_string())
      fail(tf_path, what + ": missing string 'file_path'");
    if (!fr.contains("transform_matrix")) fail(tf_path, what + ": missing 'transform_matrix'");
    Mat4 c2w_gl = matrix_from_json(fr["transform_matrix"], tf_path, what);
    check_pose(c2w_gl, opt.pose_tolerance, tf_path, what);

    Camera& cam = pending[n].cam;
    cam.fx = float(intrinsic(tf, fr, "fl_x", tf_path, what));
    cam.fy = float(intrinsic(tf, fr, "fl_y", tf_path, what));
    cam.cx = float(intrinsic(tf, fr, "cx", tf_path, what));
    cam.cy = float(intrinsic(tf, fr, "cy", tf_path, what));
    double w = intrinsic(tf, fr, "w", tf_path, what), h = intrinsic(tf, fr, "h", tf_path, what);
    if (w < 1 || h < 1 || w != std::floor(w) || h != std::floor(h))
      fail(tf_path, what + ": image size w, h must be positive integers");
    cam.width = int(w);
    cam.height = int(h);
    if (!(cam.fx > 0) || !(cam.fy > 0)) fail(tf_path, what + ": focal lengths must be > 0");
    if (cam.width < opt.scale_down || cam.height < opt.scale_down)
      fail(tf_path, what + ": image is smaller than scale_down");
    cam.c2w = opengl_to_opencv(c2w_gl);
    if (!distortion_warned)
      for (const char* k : {"k1", "k2", "k3", "k4", "p1", "p2"}) {
        const json* v = fr.contains(k) ? &fr[k] : tf.contains(k) ? &tf[k] : nullptr;
        if (v && v->is_number() && v->get<double>() != 0.0) {
          report.warn(tf_path.string() + ": non-zero distortion coefficients are ignored; images must be undistorted");
          distortion_warned = true;
          break;
        }
      }

    fs::path img_path = image_path(root, tf_path, opt, fr["file_path"].get<std::string>());
    std::string ext = lower_ext(img_path);
    int this_kind = ext == ".exr" || ext == ".hdr" ? 0 : 1;
    if (kind >= 0 && this_kind != kind)
      fail(img_path, "mixes HDR and LDR input (earlier frames are " + std::string(kind ? "LDR" : "HDR") + ")");
    kind = this_kind;
    pending[n].image = img_path;
    if (fr.contains("exposure")) {
      if (!fr["exposure"].is_number() || !(fr["exposure"].get<double>() > 0) ||
          !std::isfinite(fr["exposure"].get<double>()))
        fail(tf_path, what + ": 'exposure' must be a finite number > 0");
      pending[n].exposure = fr["exposure"].get<float>();
    } else {
      ++without_exposure;
    }
  }
  if (kind == 1 && without_exposure == pending.size()) {  // no frame records one: the photos' EXIF may
    std::vector<fs::path> files;
    for (const auto& p : pending) files.push_back(p.image);
    const std::vector<float> e = ldr_exposures(files, opt.exif_exposures, tf_path.string(), report);
    for (size_t n = 0; n < pending.size(); ++n) pending[n].exposure = e[n];
  } else if (kind == 1 && without_exposure > 0) {
    report.warn(tf_path.string() + ": " + std::to_string(without_exposure) + " of " + std::to_string(pending.size()) +
                " frames record no 'exposure'; they get exposure 1");
  }

  // Pass 2, in parallel: images and segmentation maps; reports merged in view order.
  scene->views.resize(use.size());
  std::vector<LoadReport> view_reports(use.size());
  parallel_views(0, use.size(), [&](size_t n) {
    const Pending& pv = pending[n];
    LoadReport& rep = view_reports[n];
    View& view = scene->views[n];
    Camera cam = pv.cam;
    view.name = pv.image.stem().string();
    view.exposure = pv.exposure;
    view.image = read_image_checked(pv.image, 3, opt.nan_policy, rep);
    check_resolution(pv.image, view.image.width, view.image.height, cam.width, cam.height,
                     tf_path.string() + " (frame " + std::to_string(use[n]) + " w, h)");
    if (!seg_dir.empty()) {
      fs::path p = segmentation_file(seg_dir, pv.image);
      IdMap m = read_id_map(p, rep);
      check_resolution(p, m.width, m.height, cam.width, cam.height, pv.image.string());
      view.object_index = to_object_index(m, opt.index_offset, n_objects, p);
    }
    if (opt.scale_down > 1) {
      const int s = opt.scale_down;
      view.image = downsample_box(view.image, s);
      view.object_index = downsample_ids(view.object_index, cam.width, cam.height, s);
      cam = downsample_camera(cam, s);
    }
    view.camera = cam;
  }, progress);
  for (auto& r : view_reports) {
    report.files.insert(report.files.end(), r.files.begin(), r.files.end());
    report.warnings.insert(report.warnings.end(), r.warnings.begin(), r.warnings.end());
    report.sanitized_values += r.sanitized_values;
  }
  scene->ldr = kind == 1;
  // View names must be unique: they name candidate files and outputs.
  std::vector<std::string> names;
  for (const View& v : scene->views) names.push_back(v.name);
  std::sort(names.begin(), names.end());
  auto dup = std::adjacent_find(names.begin(), names.end());
  if (dup != names.end()) fail(tf_path, "two frames share the image name '" + *dup + "'");
  validate_scene(*scene, root);
  return scene;
}

}  // namespace iif::scene
