// Pieces shared by the scene loaders: options, the load report (warnings + files read),
// checked image reading (NaN/Inf policy, resolution checks), integer id maps, pose checks and
// conversions, downsampling by an integer factor, and the file fingerprint used as cache key.
#pragma once
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/math.h"
#include "iif/hash.h"
#include "scene/scene.h"

namespace iif::scene {

// Thrown for every bad input; the message names the file and the problem.
struct LoadError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what);

enum class NanPolicy { Refuse, Sanitize };
enum class ImageKind { Auto, Hdr, Ldr };  // Auto: .exr when view 0 has one, else .png
enum class ObjectFrom { Group, Material };

struct LoadOptions {
  ObjectFrom object_from = ObjectFrom::Group;  // OBJ: `o`/`g` groups or `usemtl` materials
  NanPolicy nan_policy = NanPolicy::Refuse;
  ImageKind images = ImageKind::Auto;
  int max_views = 0;    // 0 = all; else the first max_views frames
  int scale_down = 1;   // integer downsampling factor of every per-view image
  bool load_truth = true;
  int index_offset = 0;  // id map value v -> mesh object v - index_offset; negative -> background (-1)
  // nerfstudio and COLMAP (images_dir, mesh, face_property)
  std::string transforms;    // relative to the scene root; empty = search the usual names
  std::string mesh;          // relative to the scene root; empty = search the usual names
  std::string face_property; // PLY face property holding object ids; empty = object_id, then label, ...
  std::string segmentation;  // folder (relative to root) of per-view object id maps; empty = none
  std::string images_dir;    // folder (relative to root) that frames' file_path is relative to; empty = the transforms.json folder
  float pose_tolerance = 1e-3f;  // max |R^T R - I| entry accepted as a rotation
  // COLMAP only
  std::string sparse;            // model folder relative to the root; empty = sparse/0, then sparse
  bool components_when_unlabeled = true;  // a mesh without labels: objects = connected components (else one object)
  // nerfstudio without per-frame 'exposure', COLMAP: LDR exposures from the images' EXIF
  // (scene/exif_exposure.h); false: every view 1
  bool exif_exposures = true;
};

struct LoadReport {
  std::vector<std::string> warnings;
  std::vector<std::filesystem::path> files;  // every file read, in reading order
  size_t degenerate_triangles = 0;  // dropped
  size_t sanitized_values = 0;      // NaN/Inf set to 0 (nan_policy = sanitize)
  std::vector<std::string> notes;  // what the loader decided that is no problem (the node's info lines)
  void warn(std::string w) { warnings.push_back(std::move(w)); }
};

// The ground-truth folders of the FIPT names (beside the images: train/ in the FIPT layout,
// ground_truth/ in a COLMAP folder), one image per view, and the field of ViewTruth each fills.
struct TruthFolder {
  const char* name;
  int channels;
  Image ViewTruth::*field;
};
inline constexpr TruthFolder kTruthFolders[] = {{"BaseCol", 3, &ViewTruth::albedo},
                                                {"Roughness", 1, &ViewTruth::roughness},
                                                {"Metallic", 1, &ViewTruth::metallic},
                                                {"Emit", 3, &ViewTruth::emission}};

// JSON file (errors: missing, unreadable, invalid JSON with the parser's message).
nlohmann::json read_json(const std::filesystem::path& path, LoadReport& report);
// A 4x4 row-major matrix from nested arrays; `what` names the frame in errors.
Mat4 matrix_from_json(const nlohmann::json& m, const std::filesystem::path& file, const std::string& what);

// Checked image read. Refuses a missing or undecodable file, and NaN/Inf values unless the
// policy sanitises them (set to 0, counted in the report). `channels` > 0 keeps the first
// `channels` channels (a 1-channel file is replicated); 0 keeps the file's channels.
Image read_image_checked(const std::filesystem::path& path, int channels, NanPolicy policy, LoadReport& report);

// Integer id map (channel 0). Integer files are read as stored (8/16/32-bit), float files
// (EXR) must hold integral values (within 1e-3). Returns ids as written.
struct IdMap {
  int width = 0, height = 0;
  std::vector<int64_t> ids;
};
IdMap read_id_map(const std::filesystem::path& path, LoadReport& report);
// Maps written ids to mesh object indices (v - offset; negative -> -1) and refuses ids past
// num_objects, naming the file, the pixel and the value.
std::vector<int32_t> to_object_index(const IdMap& m, int offset, size_t num_objects,
                                     const std::filesystem::path& path);

// Throws naming `file` unless `image` is width x height.
// The exposures of LDR images whose layout records none: relative exposures from their EXIF
// (scene/exif_exposure.h) when `use_exif` and every image has an ExposureTime, else 1 for all,
// with a warning naming `source` (the folder or file that records none) and why.
std::vector<float> ldr_exposures(const std::vector<std::filesystem::path>& images, bool use_exif,
                                 const std::string& source, LoadReport& report);

void check_resolution(const std::filesystem::path& file, int width, int height, int expect_w, int expect_h,
                      const std::string& against);

// Pose checks: finite entries, last row (0 0 0 1), rotation orthonormal within tolerance and
// det +1 (a reflection or a scaled/singular matrix is refused). `what` names the frame.
void check_pose(const Mat4& c2w, float tolerance, const std::filesystem::path& file, const std::string& what);
// FIPT/IRIS files: camera x left, y up, z forward -> ours (OpenCV): c2w * diag(-1, -1, 1, 1).
Mat4 fipt_to_opencv(const Mat4& c2w_file);
// nerfstudio / OpenGL: x right, y up, z backward -> ours: c2w[:3, 1:3] *= -1.
Mat4 opengl_to_opencv(const Mat4& c2w_gl);

// Downsampling by an integer factor s: box average of full s x s blocks (the remainder row /
// column is cropped), so pixel x' covers x in [s x', s x' + s) and intrinsics scale by 1/s.
Image downsample_box(const Image& im, int s);
std::vector<int32_t> downsample_ids(const std::vector<int32_t>& ids, int width, int height, int s);  // majority
Camera downsample_camera(const Camera& c, int s);

// Hash of (path, size, mtime) of each file; a missing file hashes as "missing" (never throws).
Hash128 fingerprint_files(const std::vector<std::filesystem::path>& files);
// Every regular file under `dir`, recursively, sorted (empty when it does not exist).
std::vector<std::filesystem::path> files_under(const std::filesystem::path& dir);

using ProgressFn = std::function<void(double fraction)>;

// Runs body(i) for i in [first, n) on TBB worker threads, in chunks; after each chunk, on the
// calling thread, calls progress(done / n) (which may throw to cancel). When bodies throw, the
// exception of the lowest index is rethrown once its chunk is done — the same error a
// sequential loop would report first. Bodies must only touch their own index's data.
void parallel_views(size_t first, size_t n, const std::function<void(size_t)>& body, const ProgressFn& progress);

// Sanity on the assembled scene: object ids of triangles and pixels in range, views non-empty.
void validate_scene(const Scene& s, const std::filesystem::path& root);

}  // namespace iif::scene
