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

// The phases of load_fipt, in order: cameras, images, exposures, truth response, mesh, poses,
// views, object ids. Each throws LoadError (fail) naming the file at the first problem.

// cameras: what train/transforms.json says.
struct FiptCameras {
  double angle = 0;  // camera_angle_x, in (0, pi)
  json frames;       // a non-empty array
};

// cameras: reads and checks transforms.json's camera_angle_x and frames.
FiptCameras read_cameras(const fs::path& tf_path, LoadReport& report) {
  json tf = read_json(tf_path, report);
  if (!tf.is_object() || !tf.contains("camera_angle_x") || !tf["camera_angle_x"].is_number())
    fail(tf_path, "missing number 'camera_angle_x'");
  FiptCameras cams;
  cams.angle = tf["camera_angle_x"].get<double>();
  if (!std::isfinite(cams.angle) || cams.angle <= 0 || cams.angle >= kPi)
    fail(tf_path, "camera_angle_x = " + std::to_string(cams.angle) + " is not in (0, pi)");
  if (!tf.contains("frames") || !tf["frames"].is_array() || tf["frames"].empty())
    fail(tf_path, "missing or empty 'frames' array");
  cams.frames = std::move(tf["frames"]);
  return cams;
}

// images: whether the input images are LDR .png (true) or HDR .exr: as `kind` says, else by what
// view 0 has (.exr first).
bool images_are_ldr(const fs::path& image_dir, ImageKind kind) {
  if (kind == ImageKind::Hdr) return false;
  if (kind == ImageKind::Ldr) return true;
  std::error_code ec;
  const fs::path first_exr = image_dir / (fipt_view_name(0) + ".exr"), first_png = image_dir / (fipt_view_name(0) + ".png");
  if (fs::exists(first_exr, ec)) return false;
  if (fs::exists(first_png, ec)) return true;
  fail(first_exr, "file not found (nor " + first_png.filename().string() + "): no input images");
}

// images: one view image per frame of transforms.json.
void check_image_count(const fs::path& image_dir, const std::string& ext, size_t n_frames, const fs::path& tf_path) {
  size_t n_images = count_view_files(image_dir, ext);
  if (n_images != n_frames)
    fail(image_dir, "frame count mismatch: " + std::to_string(n_images) + " " + ext + " images, but " +
                        tf_path.string() + " has " + std::to_string(n_frames) + " frames");
}

// exposures: an LDR scene's exposure.npy, [N] or [N, 1], each finite and > 0; 1 for every view
// (with a warning) when the file is absent.
std::vector<float> read_exposures(const fs::path& exp_path, size_t n_frames, const fs::path& tf_path, LoadReport& report) {
  std::error_code ec;
  if (!fs::exists(exp_path, ec)) {
    report.warn(exp_path.string() + ": not found; every LDR view gets exposure 1");
    return std::vector<float>(n_frames, 1.0f);
  }
  npy::Array a = read_npy(exp_path, report);
  bool ok = (a.shape.size() == 1) || (a.shape.size() == 2 && a.shape[1] == 1);
  if (!ok) fail(exp_path, "shape " + a.shape_string() + ", expected (" + std::to_string(n_frames) + ",)");
  if (size_t(a.shape[0]) != n_frames)
    fail(exp_path, "frame count mismatch: " + std::to_string(a.shape[0]) + " exposures, but " + tf_path.string() +
                       " has " + std::to_string(n_frames) + " frames");
  std::vector<float> exposure = a.as_float();
  for (size_t i = 0; i < n_frames; ++i)
    if (!std::isfinite(exposure[i]) || exposure[i] <= 0)
      fail(exp_path, "exposure of frame " + std::to_string(i) + " is " + std::to_string(exposure[i]) +
                         " (must be finite and > 0)");
  return exposure;
}

// truth response: crf.npy, [3, K >= 2] finite samples, into `crf`; a channel that is not
// monotone is a warning.
void read_truth_crf(const fs::path& crf_path, CrfTable& crf, LoadReport& report) {
  npy::Array a = read_npy(crf_path, report);
  if (a.shape.size() != 2 || a.shape[0] != 3 || a.shape[1] < 2)
    fail(crf_path, "shape " + a.shape_string() + ", expected (3, 1024)");
  auto v = a.as_float();
  size_t k = size_t(a.shape[1]);
  for (int c = 0; c < 3; ++c) {
    crf.curve[c].assign(v.begin() + c * k, v.begin() + (c + 1) * k);
    for (size_t i = 0; i < k; ++i) {
      float x = crf.curve[c][i];
      if (!std::isfinite(x)) fail(crf_path, "non-finite CRF value at [" + std::to_string(c) + ", " + std::to_string(i) + "]");
      if (i && x < crf.curve[c][i - 1] - 1e-6f) {
        report.warn(crf_path.string() + ": CRF channel " + std::to_string(c) + " is not monotone");
        break;
      }
    }
  }
}

// poses: the first n_views frames' camera-to-world matrices as the file has them, each checked to
// be a rigid transform; in frame order, so that their errors come before any image's.
std::vector<Mat4> read_poses(const json& frames, size_t n_views, float tolerance, const fs::path& tf_path) {
  std::vector<Mat4> c2w_file(n_views);
  for (size_t i = 0; i < n_views; ++i) {
    const std::string what = "frame " + std::to_string(i);
    const json& fr = frames[i];
    if (!fr.is_object() || !fr.contains("transform_matrix")) fail(tf_path, what + ": missing 'transform_matrix'");
    c2w_file[i] = matrix_from_json(fr["transform_matrix"], tf_path, what);
    check_pose(c2w_file[i], tolerance, tf_path, what);
  }
  return c2w_file;
}

// views: what reading one view needs besides its index — the folders, and what the scene-level
// phases found.
struct ViewInputs {
  const LoadOptions& opt;
  fs::path train, image_dir, index_dir;
  std::string ext;                     // ".png" (LDR) or ".exr"
  bool have_index;                     // train/IndexMA/ exists
  bool have_truth[4];                  // per kTruthFolders entry (only with load_truth)
  double angle;                        // camera_angle_x
  const std::vector<Mat4>& c2w_file;   // read_poses
  const std::vector<float>& exposure;  // read_exposures
  size_t n_objects;                    // of the mesh
  int W0 = 0, H0 = 0;                  // view 0's resolution, set when view 0 is read
};

// views: view i — its image (view 0's resolution), camera, exposure, object ids and truth maps,
// downsampled by scale_down — with the files it read and its warnings in `rep`.
void read_view(ViewInputs& in, size_t i, View& view, LoadReport& rep) {
  const LoadOptions& opt = in.opt;
  view.name = fipt_view_name(i);
  const fs::path img_path = in.image_dir / (view.name + in.ext);
  view.image = read_image_checked(img_path, 3, opt.nan_policy, rep);
  const int W = view.image.width, H = view.image.height;
  if (i == 0) {
    in.W0 = W;
    in.H0 = H;
  } else {
    check_resolution(img_path, W, H, in.W0, in.H0, (in.image_dir / (fipt_view_name(0) + in.ext)).string());
  }
  if (W < opt.scale_down || H < opt.scale_down)
    fail(img_path, "image " + std::to_string(W) + "x" + std::to_string(H) + " is smaller than scale_down");

  Camera cam;
  cam.width = W;
  cam.height = H;
  cam.fx = cam.fy = float(0.5 * W / std::tan(0.5 * in.angle));
  cam.cx = 0.5f * W;
  cam.cy = 0.5f * H;
  cam.c2w = fipt_to_opencv(in.c2w_file[i]);
  view.exposure = in.exposure[i];

  if (in.have_index) {
    fs::path p = view_file(in.index_dir, view.name);
    IdMap m = read_id_map(p, rep);
    check_resolution(p, m.width, m.height, W, H, img_path.string());
    view.object_index = to_object_index(m, opt.index_offset, in.n_objects, p);
  }
  for (int t = 0; t < 4; ++t) {
    if (!in.have_truth[t]) continue;
    fs::path p = view_file(in.train / kTruthFolders[t].name, view.name);
    Image im = read_image_checked(p, kTruthFolders[t].channels, opt.nan_policy, rep);
    check_resolution(p, im.width, im.height, W, H, img_path.string());
    view.truth.*kTruthFolders[t].field = std::move(im);
  }

  if (opt.scale_down > 1) {
    const int s = opt.scale_down;
    view.image = downsample_box(view.image, s);
    view.object_index = downsample_ids(view.object_index, W, H, s);
    for (int t = 0; t < 4; ++t) view.truth.*kTruthFolders[t].field = downsample_box(view.truth.*kTruthFolders[t].field, s);
    cam = downsample_camera(cam, s);
  }
  view.camera = cam;
}

// views: every view, each with its own report, merged into `report` in view order afterwards.
// View 0 goes alone first: every other view must have its resolution; the rest run in parallel.
void read_views(ViewInputs& in, std::vector<View>& views, LoadReport& report, const ProgressFn& progress) {
  const size_t n_views = views.size();
  std::vector<LoadReport> view_reports(n_views);
  auto load_view = [&](size_t i) { read_view(in, i, views[i], view_reports[i]); };
  load_view(0);
  if (progress) progress(1.0 / double(n_views));
  parallel_views(1, n_views, load_view, progress);
  for (auto& r : view_reports) {
    report.files.insert(report.files.end(), r.files.begin(), r.files.end());
    report.warnings.insert(report.warnings.end(), r.warnings.begin(), r.warnings.end());
    report.sanitized_values += r.sanitized_values;
  }
}

// object ids: train/IndexMA/object_ids.txt is informational (the id maps are authoritative), so
// it is only validated against the mesh: every token an integer naming a mesh object; a line
// count other than the frame count is a warning.
void check_object_ids(const fs::path& ids_path, int index_offset, size_t n_objects, size_t n_frames, LoadReport& report) {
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
      long long o = v - index_offset;
      if (o >= (long long)n_objects)
        fail(ids_path, "line " + std::to_string(lines + 1) + ": object id out of range: " + std::to_string(v) +
                           ", but the mesh has " + std::to_string(n_objects) + " objects");
    }
    if (any || !line.empty()) ++lines;
  }
  if (lines != n_frames)
    report.warn(ids_path.string() + ": " + std::to_string(lines) + " lines, but there are " + std::to_string(n_frames) +
                " frames");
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
  const FiptCameras cams = read_cameras(tf_path, report);
  const size_t n_frames = cams.frames.size();
  const bool ldr = images_are_ldr(image_dir, opt.images);
  const std::string ext = ldr ? ".png" : ".exr";
  check_image_count(image_dir, ext, n_frames, tf_path);
  const std::vector<float> exposure = ldr ? read_exposures(train / "Image" / "cam" / "exposure.npy", n_frames, tf_path, report)
                                          : std::vector<float>(n_frames, 1.0f);
  auto scene = std::make_shared<Scene>();
  scene->root = root;
  scene->ldr = ldr;
  const fs::path crf_path = train / "Image" / "cam" / "crf.npy";
  if (opt.load_truth && fs::exists(crf_path, ec)) read_truth_crf(crf_path, scene->truth_crf, report);
  scene->mesh = load_obj_mesh(root / "scene.obj", opt.object_from, report);

  const size_t n_views = opt.max_views > 0 ? std::min(n_frames, size_t(opt.max_views)) : n_frames;
  const std::vector<Mat4> c2w_file = read_poses(cams.frames, n_views, opt.pose_tolerance, tf_path);
  const fs::path index_dir = train / "IndexMA";
  ViewInputs in{opt, train, image_dir, index_dir, ext, fs::is_directory(index_dir, ec), {}, cams.angle, c2w_file, exposure,
                scene->mesh.num_objects()};
  if (opt.load_truth)
    for (int t = 0; t < 4; ++t) in.have_truth[t] = fs::is_directory(train / kTruthFolders[t].name, ec);
  scene->views.resize(n_views);
  read_views(in, scene->views, report, progress);
  const fs::path ids_path = index_dir / "object_ids.txt";
  if (in.have_index && fs::exists(ids_path, ec)) check_object_ids(ids_path, opt.index_offset, in.n_objects, n_frames, report);
  validate_scene(*scene, root);
  return scene;
}

}  // namespace iif::scene
