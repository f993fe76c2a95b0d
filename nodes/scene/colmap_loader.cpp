#include "scene/colmap_loader.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "scene/colmap_camera.h"
#include "scene/colmap_model.h"
#include "scene/mesh_components.h"
#include "scene/mesh_load.h"

namespace fs = std::filesystem;

namespace iif::scene {
namespace {

const char* const kMeshCandidates[] = {"scene.obj", "mesh.ply", "scene.ply"};
const char* const kImageExtensions[] = {".exr", ".hdr", ".png", ".jpg", ".jpeg", ".JPG", ".PNG", ".JPEG"};


std::string lower_ext(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

fs::path images_dir(const fs::path& root, const LoadOptions& opt) {
  return root / (opt.images_dir.empty() ? "images" : opt.images_dir);
}

// The image file of a model image: its name, else the same stem with another extension.
fs::path find_image(const fs::path& dir, const std::string& name) {
  std::error_code ec;
  fs::path exact = dir / name;
  if (fs::exists(exact, ec)) return exact;
  for (const char* ext : kImageExtensions) {
    fs::path p = exact;
    p.replace_extension(ext);
    if (fs::exists(p, ec)) return p;
  }
  return {};
}

// Per-view file of a truth folder: <stem>.exr, or .png where only that exists.
fs::path truth_file(const fs::path& dir, const std::string& stem) {
  fs::path exr = dir / (stem + ".exr"), png = dir / (stem + ".png");
  std::error_code ec;
  return !fs::exists(exr, ec) && fs::exists(png, ec) ? png : exr;
}

float distance_to_box(const Vec3f& p, const Vec3f& lo, const Vec3f& hi) {
  Vec3f d = vmax(vmax(lo - p, p - hi), Vec3f(0.0f));
  return length(d);
}

// The mesh must be in the model's frame: some camera centre within one box diagonal of the
// mesh's bounding box (error); most sparse points inside the box grown by 10% (warning).
void check_mesh_near_cameras(const Mesh& mesh, const fs::path& mesh_file, const std::vector<View>& views,
                             const std::vector<Vec3f>& points, const fs::path& points_file, LoadReport& report) {
  Vec3f lo(INFINITY), hi(-INFINITY);
  for (const auto& t : mesh.triangles)
    for (uint32_t i : t) lo = vmin(lo, mesh.positions[i]), hi = vmax(hi, mesh.positions[i]);
  const float diag = length(hi - lo);
  float nearest = INFINITY;
  std::string nearest_name;
  for (const View& v : views) {
    float d = distance_to_box(v.camera.c2w.translation(), lo, hi);
    if (d < nearest) nearest = d, nearest_name = v.name;
  }
  if (nearest > diag)
    fail(mesh_file, "the mesh is far from the cameras: its bounding box has diagonal " + std::to_string(diag) +
                        ", but the nearest camera centre (image '" + nearest_name + "') is " + std::to_string(nearest) +
                        " away; is the mesh in the COLMAP model's frame (model_aligner)?");
  if (points.empty()) return;
  const Vec3f grow(0.1f * diag);
  size_t inside = 0;
  for (const Vec3f& p : points) inside += distance_to_box(p, lo - grow, hi + grow) == 0.0f;
  if (2 * inside < points.size())
    report.warn(points_file.string() + ": only " + std::to_string(inside) + " of " + std::to_string(points.size()) +
                " sparse points lie within the mesh's bounding box (+10%); is the model aligned to the mesh?");
}

}  // namespace

fs::path colmap_model_dir(const fs::path& root, const LoadOptions& opt) {
  if (!opt.sparse.empty()) return root / opt.sparse;
  return find_colmap_model_dir(root);
}

fs::path colmap_mesh_path(const fs::path& root, const LoadOptions& opt) {
  if (!opt.mesh.empty()) return root / opt.mesh;
  std::error_code ec;
  for (const char* c : kMeshCandidates)
    if (fs::exists(root / c, ec)) return root / c;
  return {};
}

std::vector<fs::path> colmap_input_files(const fs::path& root, const LoadOptions& opt) {
  std::vector<fs::path> files;
  fs::path dir = colmap_model_dir(root, opt);
  if (dir.empty()) dir = root / "sparse" / "0";
  for (const char* stem : {"cameras", "images", "points3D"})
    for (const char* ext : {".bin", ".txt"}) files.push_back(dir / (std::string(stem) + ext));
  fs::path mesh = colmap_mesh_path(root, opt);
  files.push_back(mesh.empty() ? root / kMeshCandidates[0] : mesh);
  for (auto& f : files_under(images_dir(root, opt))) files.push_back(f);
  for (auto& f : files_under(root / "ground_truth")) files.push_back(f);
  return files;
}

std::shared_ptr<Scene> load_colmap(const fs::path& root, const LoadOptions& opt, LoadReport& report,
                                   const ProgressFn& progress) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) fail(root, "scene folder not found");
  if (opt.scale_down < 1) fail(root, "scale_down must be >= 1");
  const fs::path model_dir = colmap_model_dir(root, opt);
  if (model_dir.empty()) fail(root / "sparse" / "0", "no COLMAP model (cameras.bin or cameras.txt) here nor in sparse/");
  ColmapModel model = read_colmap_model(model_dir, report);
  const fs::path img_dir = images_dir(root, opt);
  if (!fs::is_directory(img_dir, ec)) fail(img_dir, "image folder not found");

  fs::path mesh_path = colmap_mesh_path(root, opt);
  if (mesh_path.empty()) fail(root / "scene.obj", "file not found (nor mesh.ply, scene.ply; set the 'mesh' parameter)");
  auto scene = std::make_shared<Scene>();
  scene->root = root;
  bool labelled = true;
  if (lower_ext(mesh_path) == ".obj") {
    scene->mesh = load_obj_mesh(mesh_path, opt.object_from, report);
    labelled = scene->mesh.object_names != std::vector<std::string>{"default"};
  } else {
    scene->mesh = load_ply_mesh(mesh_path, opt.face_property, report, &labelled);
  }
  if (!labelled) {
    if (opt.components_when_unlabeled) {
      size_t n = objects_from_components(scene->mesh);
      report.warn(mesh_path.string() + ": no per-face object labels; objects are its " + std::to_string(n) +
                  " connected components (" + std::to_string(scene->mesh.num_objects()) + " objects)");
    } else {
      report.warn(mesh_path.string() + ": no per-face object labels; the whole mesh is one object");
    }
  }
  const size_t n_objects = scene->mesh.num_objects();

  // Views: the model's images by name.
  std::vector<const ColmapImage*> images;
  for (const auto& im : model.images) images.push_back(&im);
  std::sort(images.begin(), images.end(), [](auto* a, auto* b) { return a->name < b->name; });
  {
    std::map<std::string, std::string> stem_owner;
    for (auto* im : images) {
      std::string stem = fs::path(im->name).stem().string();
      auto [it, inserted] = stem_owner.emplace(stem, im->name);
      if (!inserted)
        fail(model.images_file, "images '" + it->second + "' and '" + im->name + "' share the view name '" + stem + "'");
    }
    // Images on disk the model lacks: COLMAP did not register them. Skipped, said once.
    std::set<std::string> known;
    for (auto* im : images) known.insert(fs::path(im->name).replace_extension().string());
    std::vector<std::string> unregistered;
    for (auto& f : files_under(img_dir)) {
      fs::path rel = fs::relative(f, img_dir, ec);
      if (!known.count(fs::path(rel).replace_extension().string())) unregistered.push_back(rel.string());
    }
    if (!unregistered.empty())
      report.warn(img_dir.string() + ": " + std::to_string(unregistered.size()) +
                  " images are not in the COLMAP model (not registered) and are skipped, e.g. '" + unregistered[0] + "'");
  }
  if (opt.max_views > 0 && images.size() > size_t(opt.max_views)) images.resize(size_t(opt.max_views));

  // Pass 1, in name order: cameras, poses, files (cheap; errors in a stable order).
  struct Pending {
    const ColmapImage* image;
    const ColmapCamera* camera;
    Camera cam;
    bool undistort = false;
    fs::path file;
    float exposure = 1;
  };
  std::vector<Pending> pending;
  int kind = -1;  // 0 HDR, 1 LDR
  for (auto* im : images) {
    const std::string what = "image " + std::to_string(im->id) + " '" + im->name + "'";
    Pending p{im, model.camera(im->camera_id), {}, false, {}};
    PinholeFromColmap pin = pinhole_from_colmap(*p.camera, model.cameras_file);
    p.undistort = pin.distorted;
    p.cam.width = pin.width, p.cam.height = pin.height;
    p.cam.fx = pin.fx, p.cam.fy = pin.fy, p.cam.cx = pin.cx, p.cam.cy = pin.cy;
    p.cam.c2w = colmap_cam_to_world(im->qvec, im->tvec);
    check_pose(p.cam.c2w, opt.pose_tolerance, model.images_file, what);
    if (p.cam.width < opt.scale_down || p.cam.height < opt.scale_down)
      fail(model.cameras_file, "camera " + std::to_string(p.camera->id) + ": image is smaller than scale_down");
    p.file = find_image(img_dir, im->name);
    if (p.file.empty())
      fail(img_dir / im->name, "file not found (named by " + what + " in " + model.images_file.string() + ")");
    std::string ext = lower_ext(p.file);
    int this_kind = ext == ".exr" || ext == ".hdr" ? 0 : 1;
    if (kind >= 0 && this_kind != kind)
      fail(p.file, "mixes HDR and LDR input (earlier images are " + std::string(kind ? "LDR" : "HDR") + ")");
    kind = this_kind;
    pending.push_back(std::move(p));
  }
  if (pending.empty()) fail(model.images_file, "no images to load");
  if (kind == 1) {  // COLMAP records no exposures: the photos' EXIF may
    std::vector<fs::path> files;
    for (const auto& p : pending) files.push_back(p.file);
    const std::vector<float> e = ldr_exposures(files, opt.exif_exposures, img_dir.string(), report);
    for (size_t n = 0; n < pending.size(); ++n) pending[n].exposure = e[n];
  }
  bool have_truth[4] = {false, false, false, false};
  const fs::path truth_dir = root / "ground_truth";
  if (opt.load_truth)
    for (int t = 0; t < 4; ++t) have_truth[t] = fs::is_directory(truth_dir / kTruthFolders[t].name, ec);
  const bool have_index = fs::is_directory(truth_dir / "IndexMA", ec);

  // Pass 2, in parallel: images (undistorted where the model says so), truth, id maps.
  scene->views.resize(pending.size());
  std::vector<LoadReport> view_reports(pending.size());
  std::vector<size_t> outside(pending.size(), 0);
  parallel_views(0, pending.size(), [&](size_t n) {
    const Pending& pv = pending[n];
    LoadReport& rep = view_reports[n];
    View& view = scene->views[n];
    Camera cam = pv.cam;
    const std::string stem = fs::path(pv.image->name).stem().string();
    view.name = stem;
    view.exposure = pv.exposure;
    view.image = read_image_checked(pv.file, 3, opt.nan_policy, rep);
    check_resolution(pv.file, view.image.width, view.image.height, cam.width, cam.height,
                     "camera " + std::to_string(pv.camera->id) + " of " + model.cameras_file.string());
    if (pv.undistort) view.image = undistort_image(view.image, *pv.camera, outside[n]);
    for (int t = 0; t < 4; ++t) {
      if (!have_truth[t]) continue;
      // Truth maps are per image, on the photo's pixel grid, so they are undistorted with it.
      fs::path p = truth_file(truth_dir / kTruthFolders[t].name, stem);
      Image im = read_image_checked(p, kTruthFolders[t].channels, opt.nan_policy, rep);
      check_resolution(p, im.width, im.height, cam.width, cam.height, pv.file.string());
      size_t ignored = 0;
      if (pv.undistort) im = undistort_image(im, *pv.camera, ignored);
      view.truth.*kTruthFolders[t].field = std::move(im);
    }
    if (have_index) {
      fs::path p = truth_file(truth_dir / "IndexMA", stem);
      IdMap m = read_id_map(p, rep);
      check_resolution(p, m.width, m.height, cam.width, cam.height, pv.file.string());
      view.object_index = to_object_index(m, opt.index_offset, n_objects, p);
      if (pv.undistort) view.object_index = undistort_ids(view.object_index, *pv.camera);
    }
    if (opt.scale_down > 1) {
      const int s = opt.scale_down;
      view.image = downsample_box(view.image, s);
      view.object_index = downsample_ids(view.object_index, cam.width, cam.height, s);
      for (int t = 0; t < 4; ++t) view.truth.*kTruthFolders[t].field = downsample_box(view.truth.*kTruthFolders[t].field, s);
      cam = downsample_camera(cam, s);
    }
    view.camera = cam;
  }, progress);
  size_t undistorted = 0, outside_total = 0;
  for (size_t n = 0; n < pending.size(); ++n) {
    const auto& r = view_reports[n];
    report.files.insert(report.files.end(), r.files.begin(), r.files.end());
    report.warnings.insert(report.warnings.end(), r.warnings.begin(), r.warnings.end());
    report.sanitized_values += r.sanitized_values;
    undistorted += pending[n].undistort;
    outside_total += outside[n];
  }
  if (undistorted)
    report.warn(model.cameras_file.string() + ": undistorted " + std::to_string(undistorted) +
                " images into pinhole cameras" +
                (outside_total ? "; " + std::to_string(outside_total) + " pixels sampled outside the photo took its edge"
                               : std::string()));
  scene->ldr = kind == 1;
  check_mesh_near_cameras(scene->mesh, mesh_path, scene->views, model.points, model.points_file, report);
  validate_scene(*scene, root);
  return scene;
}

}  // namespace iif::scene
