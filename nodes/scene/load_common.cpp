#include "scene/load_common.h"

#include <OpenImageIO/imageio.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>

#include "core/image_io.h"
#include "scene/exif_exposure.h"

namespace fs = std::filesystem;

namespace iif::scene {

void fail(const fs::path& file, const std::string& what) { throw LoadError(file.string() + ": " + what); }

nlohmann::json read_json(const fs::path& path, LoadReport& report) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "file not found");
  std::ifstream in(path);
  if (!in) fail(path, "cannot open for reading");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    fail(path, std::string("invalid JSON: ") + e.what());
  }
  report.files.push_back(path);
  return j;
}

Mat4 matrix_from_json(const nlohmann::json& m, const fs::path& file, const std::string& what) {
  if (!m.is_array() || m.size() != 4) fail(file, what + ": transform_matrix is not a 4x4 array");
  Mat4 r;
  for (int i = 0; i < 4; ++i) {
    if (!m[i].is_array() || m[i].size() != 4) fail(file, what + ": transform_matrix is not a 4x4 array");
    for (int j = 0; j < 4; ++j) {
      if (!m[i][j].is_number()) fail(file, what + ": transform_matrix entry is not a number");
      r(i, j) = m[i][j].get<float>();
    }
  }
  return r;
}


Image read_image_checked(const fs::path& path, int channels, NanPolicy policy, LoadReport& report) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "file not found");
  Image src;
  try {
    src = read_image(path);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    // image_io already prefixes the path; keep its text but make sure the file is named.
    throw LoadError(msg.find(path.string()) == std::string::npos ? path.string() + ": " + msg : msg);
  }
  report.files.push_back(path);
  if (src.empty() || src.width <= 0 || src.height <= 0) fail(path, "image is empty");
  size_t bad = 0;
  for (float& v : src.data)
    if (!std::isfinite(v)) {
      ++bad;
      if (policy == NanPolicy::Sanitize) v = 0.0f;
    }
  if (bad) {
    if (policy == NanPolicy::Refuse)
      fail(path, std::to_string(bad) + " NaN/Inf values (set nan_policy = \"sanitize\" to replace them by 0)");
    report.sanitized_values += bad;
    report.warn(path.string() + ": replaced " + std::to_string(bad) + " NaN/Inf values by 0");
  }
  if (channels <= 0 || channels == src.channels) return src;
  if (src.channels > 1 && src.channels < channels)
    fail(path, "has " + std::to_string(src.channels) + " channels, expected " + std::to_string(channels));
  Image out(src.width, src.height, channels);
  for (size_t p = 0; p < src.pixels(); ++p)
    for (int c = 0; c < channels; ++c)
      out.data[p * channels + c] = src.data[p * src.channels + std::min(c, src.channels - 1)];
  return out;
}

IdMap read_id_map(const fs::path& path, LoadReport& report) {
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "file not found");
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) fail(path, "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  IdMap m;
  m.width = spec.width;
  m.height = spec.height;
  size_t n = size_t(spec.width) * spec.height;
  m.ids.resize(n);
  auto base = spec.format.basetype;
  using BT = OIIO::TypeDesc::BASETYPE;
  if (base == BT::UINT8 || base == BT::UINT16 || base == BT::UINT32 || base == BT::INT8 || base == BT::INT16 ||
      base == BT::INT32) {
    // Read the unsigned types as their own type: the stored integer is what we want, not
    // OIIO's normalised conversion between integer types.
    auto read_as = [&](auto tag, OIIO::TypeDesc td) {
      std::vector<decltype(tag)> b(n);
      if (!in->read_image(0, 0, 0, 1, td, b.data())) fail(path, "cannot decode image: " + in->geterror());
      for (size_t k = 0; k < n; ++k) m.ids[k] = int64_t(b[k]);
    };
    if (base == BT::UINT8) read_as(uint8_t{}, OIIO::TypeDesc::UINT8);
    else if (base == BT::UINT16) read_as(uint16_t{}, OIIO::TypeDesc::UINT16);
    else if (base == BT::UINT32) read_as(uint32_t{}, OIIO::TypeDesc::UINT32);
    else if (base == BT::INT8) read_as(int8_t{}, OIIO::TypeDesc::INT8);
    else if (base == BT::INT16) read_as(int16_t{}, OIIO::TypeDesc::INT16);
    else read_as(int32_t{}, OIIO::TypeDesc::INT32);
  } else {
    std::vector<float> buf(n);
    if (!in->read_image(0, 0, 0, 1, OIIO::TypeDesc::FLOAT, buf.data()))
      fail(path, "cannot decode image: " + in->geterror());
    for (size_t k = 0; k < n; ++k) {
      float v = buf[k];
      if (!std::isfinite(v) || std::fabs(v - std::round(v)) > 1e-3f || std::fabs(v) > 2e9f)
        fail(path, "pixel (" + std::to_string(k % spec.width) + ", " + std::to_string(k / spec.width) +
                       ") holds " + std::to_string(v) + ", not an integer object id");
      m.ids[k] = int64_t(std::lround(v));
    }
  }
  in->close();
  report.files.push_back(path);
  return m;
}

std::vector<int32_t> to_object_index(const IdMap& m, int offset, size_t num_objects, const fs::path& path) {
  std::vector<int32_t> out(m.ids.size());
  for (size_t k = 0; k < m.ids.size(); ++k) {
    int64_t o = m.ids[k] - offset;
    if (o < 0) {
      out[k] = -1;
    } else if (o >= int64_t(num_objects)) {
      fail(path, "object id out of range: pixel (" + std::to_string(k % m.width) + ", " + std::to_string(k / m.width) +
                     ") holds " + std::to_string(m.ids[k]) + " (object " + std::to_string(o) + " with index_offset " +
                     std::to_string(offset) + "), but the mesh has " + std::to_string(num_objects) + " objects");
    } else {
      out[k] = int32_t(o);
    }
  }
  return out;
}

std::vector<float> ldr_exposures(const std::vector<fs::path>& images, bool use_exif, const std::string& source,
                                 LoadReport& report) {
  std::vector<float> unit(images.size(), 1.0f);
  if (!use_exif) {
    report.notes.push_back(source + ": LDR exposures not read from EXIF (exposures: unit); every view gets 1");
    return unit;
  }
  std::vector<ExifExposure> exif;
  for (const auto& f : images) exif.push_back(read_exif_exposure(f));
  std::string why, note;
  auto rel = relative_exposures(exif, images, &why, &note);
  if (!rel) {
    report.warn(source + ": records no exposures and " + why + ", so every LDR view gets exposure 1");
    return unit;
  }
  const auto [lo, hi] = std::minmax_element(rel->begin(), rel->end());
  report.notes.push_back(source + ": LDR exposures from the images' EXIF (ExposureTime x ISO / FNumber^2, over the "
                         "median): " + std::to_string(*lo) + " to " + std::to_string(*hi) +
                         (note.empty() ? "" : "; " + note));
  return *rel;
}

void check_resolution(const fs::path& file, int width, int height, int expect_w, int expect_h,
                      const std::string& against) {
  if (width != expect_w || height != expect_h)
    fail(file, "resolution mismatch: " + std::to_string(width) + "x" + std::to_string(height) + ", but " + against +
                   " is " + std::to_string(expect_w) + "x" + std::to_string(expect_h));
}

void check_pose(const Mat4& c2w, float tolerance, const fs::path& file, const std::string& what) {
  for (float v : c2w.m)
    if (!std::isfinite(v)) fail(file, what + ": pose has a non-finite entry");
  float row = std::fabs(c2w(3, 0)) + std::fabs(c2w(3, 1)) + std::fabs(c2w(3, 2)) + std::fabs(c2w(3, 3) - 1.0f);
  if (row > tolerance) fail(file, what + ": pose's last row is not (0, 0, 0, 1)");
  float worst = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      float d = 0;
      for (int k = 0; k < 3; ++k) d += c2w(k, i) * c2w(k, j);
      worst = std::max(worst, std::fabs(d - (i == j ? 1.0f : 0.0f)));
    }
  float det = c2w(0, 0) * (c2w(1, 1) * c2w(2, 2) - c2w(1, 2) * c2w(2, 1)) -
              c2w(0, 1) * (c2w(1, 0) * c2w(2, 2) - c2w(1, 2) * c2w(2, 0)) +
              c2w(0, 2) * (c2w(1, 0) * c2w(2, 1) - c2w(1, 1) * c2w(2, 0));
  if (std::fabs(det) < 1e-6f) fail(file, what + ": pose rotation is singular (det " + std::to_string(det) + ")");
  if (worst > tolerance)
    fail(file, what + ": pose rotation is not orthonormal (max |R^T R - I| = " + std::to_string(worst) +
                   ", tolerance " + std::to_string(tolerance) + ")");
  if (det < 0) fail(file, what + ": pose rotation is a reflection (det " + std::to_string(det) + ")");
}

Mat4 fipt_to_opencv(const Mat4& c) {
  Mat4 r = c;
  for (int i = 0; i < 3; ++i) {
    r(i, 0) = -c(i, 0);
    r(i, 1) = -c(i, 1);
  }
  return r;
}

Mat4 opengl_to_opencv(const Mat4& c) {
  Mat4 r = c;
  for (int i = 0; i < 3; ++i) {
    r(i, 1) = -c(i, 1);
    r(i, 2) = -c(i, 2);
  }
  return r;
}

Image downsample_box(const Image& im, int s) {
  if (s <= 1 || im.empty()) return im;
  int w = im.width / s, h = im.height / s;
  Image out(w, h, im.channels);
  float inv = 1.0f / float(s * s);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < im.channels; ++c) {
        float sum = 0;
        for (int dy = 0; dy < s; ++dy)
          for (int dx = 0; dx < s; ++dx) sum += im.at(x * s + dx, y * s + dy, c);
        out.at(x, y, c) = sum * inv;
      }
  return out;
}

std::vector<int32_t> downsample_ids(const std::vector<int32_t>& ids, int width, int height, int s) {
  if (s <= 1 || ids.empty()) return ids;
  int w = width / s, h = height / s;
  std::vector<int32_t> out(size_t(w) * h);
  std::vector<int32_t> block(size_t(s) * s);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      for (int dy = 0; dy < s; ++dy)
        for (int dx = 0; dx < s; ++dx) block[size_t(dy) * s + dx] = ids[size_t(y * s + dy) * width + x * s + dx];
      std::sort(block.begin(), block.end());
      // Majority; ties go to the smallest id, so the result is deterministic.
      int32_t best = block[0];
      size_t best_n = 0;
      for (size_t i = 0; i < block.size();) {
        size_t j = i;
        while (j < block.size() && block[j] == block[i]) ++j;
        if (j - i > best_n) {
          best_n = j - i;
          best = block[i];
        }
        i = j;
      }
      out[size_t(y) * w + x] = best;
    }
  return out;
}

Camera downsample_camera(const Camera& c, int s) {
  if (s <= 1) return c;
  Camera r = c;
  r.width = c.width / s;
  r.height = c.height / s;
  r.fx = c.fx / s;
  r.fy = c.fy / s;
  r.cx = c.cx / s;
  r.cy = c.cy / s;
  return r;
}

Hash128 fingerprint_files(const std::vector<fs::path>& files) {
  Hasher h;
  h.str("iif.scene.files.v1");
  for (const auto& f : files) {
    h.str(f.string());
    std::error_code ec;
    auto size = fs::file_size(f, ec);
    if (ec) {
      h.str("missing");
      continue;
    }
    auto mtime = fs::last_write_time(f, ec);
    int64_t ticks = ec ? 0 : int64_t(mtime.time_since_epoch().count());
    h.pod(uint64_t(size)).pod(ticks);
  }
  return h.finish();
}

std::vector<fs::path> files_under(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    if (it->is_regular_file(ec)) out.push_back(it->path());
  std::sort(out.begin(), out.end());
  return out;
}

void parallel_views(size_t first, size_t n, const std::function<void(size_t)>& body, const ProgressFn& progress) {
  const size_t chunk = std::max<size_t>(4, 2 * size_t(tbb::this_task_arena::max_concurrency()));
  for (size_t begin = first; begin < n; begin += chunk) {
    const size_t end = std::min(n, begin + chunk);
    std::vector<std::exception_ptr> errors(end - begin);
    tbb::parallel_for(begin, end, [&](size_t i) {
      try {
        body(i);
      } catch (...) {
        errors[i - begin] = std::current_exception();
      }
    });
    for (auto& e : errors)
      if (e) std::rethrow_exception(e);
    if (progress) progress(double(end) / double(n));
  }
}

void validate_scene(const Scene& s, const fs::path& root) {
  const Mesh& m = s.mesh;
  if (m.triangles.empty()) fail(root, "scene has an empty mesh");
  if (m.object_id.size() != m.triangles.size()) fail(root, "internal: per-triangle object ids do not match triangles");
  for (int32_t o : m.object_id)
    if (o < 0 || size_t(o) >= m.num_objects()) fail(root, "triangle object id " + std::to_string(o) + " out of range");
  if (s.views.empty()) fail(root, "scene has no views");
  for (const View& v : s.views) {
    if (v.image.width != v.camera.width || v.image.height != v.camera.height)
      fail(root, "view " + v.name + ": image size does not match its camera");
    if (!v.object_index.empty() && v.object_index.size() != v.image.pixels())
      fail(root, "view " + v.name + ": object index map size does not match its image");
  }
}

}  // namespace iif::scene
