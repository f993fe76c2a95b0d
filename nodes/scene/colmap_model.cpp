#include "scene/colmap_model.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace iif::scene {
namespace {

struct ModelInfo {
  ColmapModelId id;
  const char* name;
  size_t params;
};
constexpr ModelInfo kModels[] = {
    {ColmapModelId::SimplePinhole, "SIMPLE_PINHOLE", 3}, {ColmapModelId::Pinhole, "PINHOLE", 4},
    {ColmapModelId::SimpleRadial, "SIMPLE_RADIAL", 4},   {ColmapModelId::Radial, "RADIAL", 5},
    {ColmapModelId::OpenCV, "OPENCV", 8},                {ColmapModelId::OpenCVFisheye, "OPENCV_FISHEYE", 8},
    {ColmapModelId::FullOpenCV, "FULL_OPENCV", 12},      {ColmapModelId::Fov, "FOV", 5},
    {ColmapModelId::SimpleRadialFisheye, "SIMPLE_RADIAL_FISHEYE", 4},
    {ColmapModelId::RadialFisheye, "RADIAL_FISHEYE", 5}, {ColmapModelId::ThinPrismFisheye, "THIN_PRISM_FISHEYE", 12},
};

// ---- binary files: little-endian, read with a bounds-checked cursor ----------------------

struct BinReader {
  std::vector<unsigned char> data;
  size_t pos = 0;
  fs::path file;
  void need(size_t n, const std::string& what) {
    if (data.size() - pos < n)
      fail(file, "truncated at byte " + std::to_string(pos) + " while reading " + what);
  }
  template <class T>
  T pod(const std::string& what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, data.data() + pos, sizeof(T));  // the files and this host are little-endian
    pos += sizeof(T);
    return v;
  }
  std::string cstr(const std::string& what) {
    size_t end = pos;
    while (end < data.size() && data[end] != 0) ++end;
    if (end == data.size()) fail(file, "truncated: unterminated " + what);
    std::string s(reinterpret_cast<const char*>(data.data() + pos), end - pos);
    pos = end + 1;
    return s;
  }
  void skip(uint64_t n, const std::string& what) {
    if (n > data.size() - pos) fail(file, "truncated at byte " + std::to_string(pos) + " while reading " + what);
    pos += size_t(n);
  }
  // A count read from the file, refused when the remaining bytes cannot hold that many entries.
  uint64_t count(size_t min_entry_bytes, const std::string& what) {
    uint64_t n = pod<uint64_t>(what);
    if (min_entry_bytes && n > (data.size() - pos) / min_entry_bytes)
      fail(file, what + " = " + std::to_string(n) + " exceeds the file's size");
    return n;
  }
};

BinReader open_bin(const fs::path& p, LoadReport& report) {
  std::ifstream in(p, std::ios::binary);
  if (!in) fail(p, "cannot open for reading");
  BinReader r;
  r.file = p;
  r.data.assign(std::istreambuf_iterator<char>(in), {});
  if (in.bad()) fail(p, "read error");
  report.files.push_back(p);
  return r;
}

// ---- text files: '#' comments, whitespace-separated fields --------------------------------

struct TextLine {
  size_t number;
  std::string text;
};

std::vector<std::string> fields_of(const std::string& s) {
  std::istringstream ss(s);
  std::vector<std::string> f;
  std::string w;
  while (ss >> w) f.push_back(w);
  return f;
}

bool is_blank_or_comment(const std::string& s) {
  size_t i = s.find_first_not_of(" \t\r");
  return i == std::string::npos || s[i] == '#';
}

std::vector<TextLine> read_lines(const fs::path& p, LoadReport& report) {
  std::ifstream in(p);
  if (!in) fail(p, "cannot open for reading");
  std::vector<TextLine> lines;
  std::string s;
  for (size_t n = 1; std::getline(in, s); ++n) {
    if (!s.empty() && s.back() == '\r') s.pop_back();
    lines.push_back({n, s});
  }
  if (in.bad()) fail(p, "read error");
  report.files.push_back(p);
  return lines;
}

double to_double(const std::string& s, const fs::path& file, size_t line, const std::string& what) {
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v))
    fail(file, "line " + std::to_string(line) + ": " + what + " '" + s + "' is not a finite number");
  return v;
}

uint64_t to_uint(const std::string& s, const fs::path& file, size_t line, const std::string& what) {
  char* end = nullptr;
  if (s.empty() || s[0] == '-') fail(file, "line " + std::to_string(line) + ": " + what + " '" + s + "' is not a non-negative integer");
  unsigned long long v = std::strtoull(s.c_str(), &end, 10);
  if (*end != '\0') fail(file, "line " + std::to_string(line) + ": " + what + " '" + s + "' is not a non-negative integer");
  return v;
}

void check_camera(const ColmapCamera& c, const fs::path& file, const std::string& where) {
  if (c.width < 1 || c.height < 1 || c.width > 1000000 || c.height > 1000000)
    fail(file, where + ": image size " + std::to_string(c.width) + "x" + std::to_string(c.height) + " is not plausible");
  for (double v : c.params)
    if (!std::isfinite(v)) fail(file, where + ": non-finite camera parameter");
}

ColmapCamera camera_from_text(const std::vector<std::string>& f, const fs::path& file, size_t line) {
  const std::string where = "line " + std::to_string(line);
  if (f.size() < 4) fail(file, where + ": expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]");
  ColmapCamera c;
  uint64_t id = to_uint(f[0], file, line, "CAMERA_ID");
  if (id > UINT32_MAX) fail(file, where + ": CAMERA_ID out of range");
  c.id = uint32_t(id);
  auto m = colmap_model_from_name(f[1]);
  if (!m) fail(file, where + " (camera " + f[0] + "): unknown camera model '" + f[1] + "'");
  c.model = *m;
  c.width = to_uint(f[2], file, line, "WIDTH");
  c.height = to_uint(f[3], file, line, "HEIGHT");
  size_t want = colmap_model_param_count(c.model);
  if (f.size() - 4 != want)
    fail(file, where + " (camera " + f[0] + "): model " + f[1] + " takes " + std::to_string(want) + " parameters, got " +
                   std::to_string(f.size() - 4));
  for (size_t k = 4; k < f.size(); ++k) c.params.push_back(to_double(f[k], file, line, "camera parameter"));
  check_camera(c, file, where + " (camera " + f[0] + ")");
  return c;
}

std::vector<ColmapCamera> read_cameras_text(const fs::path& p, LoadReport& report) {
  std::vector<ColmapCamera> cams;
  for (const auto& l : read_lines(p, report))
    if (!is_blank_or_comment(l.text)) cams.push_back(camera_from_text(fields_of(l.text), p, l.number));
  return cams;
}

std::vector<ColmapCamera> read_cameras_bin(const fs::path& p, LoadReport& report) {
  BinReader r = open_bin(p, report);
  uint64_t n = r.count(24, "number of cameras");
  std::vector<ColmapCamera> cams;
  for (uint64_t i = 0; i < n; ++i) {
    const std::string what = "camera entry " + std::to_string(i);
    ColmapCamera c;
    c.id = r.pod<uint32_t>(what);
    int32_t model = r.pod<int32_t>(what);
    auto m = colmap_model_from_id(model);
    if (!m) fail(p, what + " (camera " + std::to_string(c.id) + "): unknown camera model id " + std::to_string(model));
    c.model = *m;
    c.width = r.pod<uint64_t>(what);
    c.height = r.pod<uint64_t>(what);
    c.params.resize(colmap_model_param_count(c.model));
    for (double& v : c.params) v = r.pod<double>(what);
    check_camera(c, p, what + " (camera " + std::to_string(c.id) + ")");
    cams.push_back(std::move(c));
  }
  if (r.pos != r.data.size()) fail(p, std::to_string(r.data.size() - r.pos) + " bytes after the last camera");
  return cams;
}

void check_image(const ColmapImage& im, const fs::path& file, const std::string& where) {
  double norm2 = 0;
  for (double q : im.qvec) norm2 += q * q;
  // COLMAP writes unit quaternions; one far from unit length means a damaged or foreign file.
  if (!(std::abs(std::sqrt(norm2) - 1.0) < 1e-2))
    fail(file, where + ": quaternion (QW QX QY QZ) has norm " + std::to_string(std::sqrt(norm2)) + ", expected 1");
  for (double t : im.tvec)
    if (!std::isfinite(t)) fail(file, where + ": non-finite translation");
  if (im.name.empty()) fail(file, where + ": empty image name");
}

std::vector<ColmapImage> read_images_text(const fs::path& p, LoadReport& report) {
  auto lines = read_lines(p, report);
  std::vector<ColmapImage> images;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (is_blank_or_comment(lines[i].text)) continue;
    const size_t ln = lines[i].number;
    const std::string where = "line " + std::to_string(ln);
    auto f = fields_of(lines[i].text);
    if (f.size() != 10) fail(p, where + ": expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, got " + std::to_string(f.size()) + " fields");
    ColmapImage im;
    uint64_t id = to_uint(f[0], p, ln, "IMAGE_ID");
    if (id > UINT32_MAX) fail(p, where + ": IMAGE_ID out of range");
    im.id = uint32_t(id);
    for (int k = 0; k < 4; ++k) im.qvec[k] = to_double(f[1 + k], p, ln, "quaternion entry");
    for (int k = 0; k < 3; ++k) im.tvec[k] = to_double(f[5 + k], p, ln, "translation entry");
    uint64_t cam = to_uint(f[8], p, ln, "CAMERA_ID");
    if (cam > UINT32_MAX) fail(p, where + ": CAMERA_ID out of range");
    im.camera_id = uint32_t(cam);
    im.name = f[9];
    check_image(im, p, where + " (image " + f[0] + " '" + im.name + "')");
    images.push_back(std::move(im));
    // Every image line is followed by its POINTS2D line (possibly empty), as (X, Y, POINT3D_ID)
    // triples; not used, but checked, so that a file without these lines is an error instead
    // of every second image being read as points.
    if (++i < lines.size()) {
      auto pts = fields_of(lines[i].text);
      bool ok = pts.size() % 3 == 0;
      for (const auto& w : pts) {
        char* end = nullptr;
        std::strtod(w.c_str(), &end);
        ok = ok && *end == '\0';
      }
      if (!ok)
        fail(p, "line " + std::to_string(lines[i].number) + ": expected the POINTS2D line (X Y POINT3D_ID triples) of image " +
                    f[0] + " '" + images.back().name + "'");
    }
  }
  return images;
}

std::vector<ColmapImage> read_images_bin(const fs::path& p, LoadReport& report) {
  BinReader r = open_bin(p, report);
  uint64_t n = r.count(4 + 7 * 8 + 4 + 1 + 8, "number of images");
  std::vector<ColmapImage> images;
  for (uint64_t i = 0; i < n; ++i) {
    const std::string what = "image entry " + std::to_string(i);
    ColmapImage im;
    im.id = r.pod<uint32_t>(what);
    for (double& q : im.qvec) q = r.pod<double>(what);
    for (double& t : im.tvec) t = r.pod<double>(what);
    im.camera_id = r.pod<uint32_t>(what);
    im.name = r.cstr(what + " name");
    uint64_t n2d = r.count(24, what + " number of 2D points");
    r.skip(n2d * 24, what + " 2D points");  // (x, y, point3D_id) each, not used
    check_image(im, p, what + " (image " + std::to_string(im.id) + " '" + im.name + "')");
    images.push_back(std::move(im));
  }
  if (r.pos != r.data.size()) fail(p, std::to_string(r.data.size() - r.pos) + " bytes after the last image");
  return images;
}

std::vector<Vec3f> read_points_text(const fs::path& p, LoadReport& report) {
  std::vector<Vec3f> pts;
  for (const auto& l : read_lines(p, report)) {
    if (is_blank_or_comment(l.text)) continue;
    auto f = fields_of(l.text);
    if (f.size() < 8 || (f.size() - 8) % 2 != 0)
      fail(p, "line " + std::to_string(l.number) + ": expected POINT3D_ID X Y Z R G B ERROR TRACK[] (pairs)");
    pts.push_back({float(to_double(f[1], p, l.number, "X")), float(to_double(f[2], p, l.number, "Y")),
                   float(to_double(f[3], p, l.number, "Z"))});
  }
  return pts;
}

std::vector<Vec3f> read_points_bin(const fs::path& p, LoadReport& report) {
  BinReader r = open_bin(p, report);
  uint64_t n = r.count(8 + 24 + 3 + 8 + 8, "number of points");
  std::vector<Vec3f> pts;
  pts.reserve(size_t(n));
  for (uint64_t i = 0; i < n; ++i) {
    const std::string what = "point entry " + std::to_string(i);
    r.pod<uint64_t>(what);
    double x = r.pod<double>(what), y = r.pod<double>(what), z = r.pod<double>(what);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) fail(p, what + ": non-finite position");
    r.skip(3 + 8, what);  // colour, reprojection error
    uint64_t track = r.count(8, what + " track length");
    r.skip(track * 8, what + " track");
    pts.push_back({float(x), float(y), float(z)});
  }
  if (r.pos != r.data.size()) fail(p, std::to_string(r.data.size() - r.pos) + " bytes after the last point");
  return pts;
}

// The .bin of a model file, else its .txt; empty when neither exists.
fs::path model_file(const fs::path& dir, const char* stem) {
  std::error_code ec;
  for (const char* ext : {".bin", ".txt"})
    if (fs::exists(dir / (std::string(stem) + ext), ec)) return dir / (std::string(stem) + ext);
  return {};
}

bool is_bin(const fs::path& p) { return p.extension() == ".bin"; }

template <class T>
void put(std::ofstream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

}  // namespace

std::optional<ColmapModelId> colmap_model_from_name(const std::string& name) {
  for (const auto& m : kModels)
    if (name == m.name) return m.id;
  return std::nullopt;
}
std::optional<ColmapModelId> colmap_model_from_id(int32_t id) {
  for (const auto& m : kModels)
    if (int32_t(m.id) == id) return m.id;
  return std::nullopt;
}
const char* colmap_model_name(ColmapModelId id) {
  for (const auto& m : kModels)
    if (m.id == id) return m.name;
  return "UNKNOWN";
}
size_t colmap_model_param_count(ColmapModelId id) {
  for (const auto& m : kModels)
    if (m.id == id) return m.params;
  return 0;
}

const ColmapCamera* ColmapModel::camera(uint32_t id) const {
  for (const auto& c : cameras)
    if (c.id == id) return &c;
  return nullptr;
}

fs::path find_colmap_model_dir(const fs::path& root) {
  for (fs::path d : {root / "sparse" / "0", root / "sparse"})
    if (!model_file(d, "cameras").empty()) return d;
  return {};
}

ColmapModel read_colmap_model(const fs::path& dir, LoadReport& report) {
  ColmapModel m;
  m.cameras_file = model_file(dir, "cameras");
  m.images_file = model_file(dir, "images");
  m.points_file = model_file(dir, "points3D");
  if (m.cameras_file.empty()) fail(dir / "cameras.bin", "file not found (nor cameras.txt)");
  if (m.images_file.empty()) fail(dir / "images.bin", "file not found (nor images.txt)");
  m.cameras = is_bin(m.cameras_file) ? read_cameras_bin(m.cameras_file, report) : read_cameras_text(m.cameras_file, report);
  m.images = is_bin(m.images_file) ? read_images_bin(m.images_file, report) : read_images_text(m.images_file, report);
  if (m.points_file.empty()) report.warn((dir / "points3D.bin").string() + ": not found (nor points3D.txt); the mesh-alignment check uses the cameras only");
  else m.points = is_bin(m.points_file) ? read_points_bin(m.points_file, report) : read_points_text(m.points_file, report);

  std::set<uint32_t> cam_ids, image_ids;
  for (const auto& c : m.cameras)
    if (!cam_ids.insert(c.id).second) fail(m.cameras_file, "camera id " + std::to_string(c.id) + " appears twice");
  if (m.cameras.empty()) fail(m.cameras_file, "no cameras");
  if (m.images.empty()) fail(m.images_file, "no images");
  for (const auto& im : m.images) {
    if (!image_ids.insert(im.id).second) fail(m.images_file, "image id " + std::to_string(im.id) + " appears twice");
    if (!cam_ids.count(im.camera_id))
      fail(m.images_file, "image " + std::to_string(im.id) + " '" + im.name + "' uses camera " + std::to_string(im.camera_id) +
                              ", which " + m.cameras_file.string() + " does not define");
  }
  return m;
}

void write_colmap_model(const fs::path& dir, const ColmapModel& m, bool binary) {
  fs::create_directories(dir);
  auto open = [&](const char* stem) {
    fs::path p = dir / (std::string(stem) + (binary ? ".bin" : ".txt"));
    std::ofstream out(p, binary ? std::ios::binary : std::ios::out);
    if (!out) throw std::runtime_error(p.string() + ": cannot open for writing");
    if (!binary) out << std::setprecision(17);
    return out;
  };
  {
    auto out = open("cameras");
    if (binary) {
      put<uint64_t>(out, m.cameras.size());
      for (const auto& c : m.cameras) {
        put<uint32_t>(out, c.id);
        put<int32_t>(out, int32_t(c.model));
        put<uint64_t>(out, c.width);
        put<uint64_t>(out, c.height);
        for (double v : c.params) put<double>(out, v);
      }
    } else {
      out << "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
      for (const auto& c : m.cameras) {
        out << c.id << ' ' << colmap_model_name(c.model) << ' ' << c.width << ' ' << c.height;
        for (double v : c.params) out << ' ' << v;
        out << '\n';
      }
    }
  }
  {
    auto out = open("images");
    if (binary) {
      put<uint64_t>(out, m.images.size());
      for (const auto& im : m.images) {
        put<uint32_t>(out, im.id);
        for (double q : im.qvec) put<double>(out, q);
        for (double t : im.tvec) put<double>(out, t);
        put<uint32_t>(out, im.camera_id);
        out.write(im.name.c_str(), std::streamsize(im.name.size() + 1));
        put<uint64_t>(out, 0);  // no 2D points
      }
    } else {
      out << "# Image list with two lines of data per image:\n"
             "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
      for (const auto& im : m.images) {
        out << im.id;
        for (double q : im.qvec) out << ' ' << q;
        for (double t : im.tvec) out << ' ' << t;
        out << ' ' << im.camera_id << ' ' << im.name << "\n\n";
      }
    }
  }
  {
    auto out = open("points3D");
    if (binary) {
      put<uint64_t>(out, m.points.size());
      for (size_t i = 0; i < m.points.size(); ++i) {
        put<uint64_t>(out, i + 1);
        for (int k = 0; k < 3; ++k) put<double>(out, m.points[i][k]);
        for (int k = 0; k < 3; ++k) put<uint8_t>(out, 128);
        put<double>(out, 0.0);
        put<uint64_t>(out, 0);
      }
    } else {
      out << "# 3D point list with one line of data per point:\n"
             "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
      for (size_t i = 0; i < m.points.size(); ++i)
        out << i + 1 << ' ' << m.points[i].x << ' ' << m.points[i].y << ' ' << m.points[i].z << " 128 128 128 0\n";
    }
  }
}

Mat4 colmap_cam_to_world(const std::array<double, 4>& q_in, const std::array<double, 3>& t) {
  double n = std::sqrt(q_in[0] * q_in[0] + q_in[1] * q_in[1] + q_in[2] * q_in[2] + q_in[3] * q_in[3]);
  const double w = q_in[0] / n, x = q_in[1] / n, y = q_in[2] / n, z = q_in[3] / n;
  // R(q), world-to-camera (COLMAP's QuaternionToRotationMatrix: Eigen's, Hamilton convention).
  const double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  // c2w = [R^T | -R^T t], computed in double before rounding to float.
  Mat4 c2w;
  for (int i = 0; i < 3; ++i) {
    double c = 0;
    for (int j = 0; j < 3; ++j) {
      c2w(i, j) = float(R[j][i]);
      c -= R[j][i] * t[j];
    }
    c2w(i, 3) = float(c);
  }
  return c2w;
}

void colmap_world_to_cam(const Mat4& c2w, std::array<double, 4>& q, std::array<double, 3>& t) {
  // R = c2w[:3,:3]^T; quaternion from R (Shepperd's method, the largest diagonal term first).
  double R[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R[i][j] = c2w(j, i);
  double tr = R[0][0] + R[1][1] + R[2][2];
  double w, x, y, z;
  if (tr > 0) {
    double s = 2 * std::sqrt(tr + 1);
    w = s / 4, x = (R[2][1] - R[1][2]) / s, y = (R[0][2] - R[2][0]) / s, z = (R[1][0] - R[0][1]) / s;
  } else if (R[0][0] > R[1][1] && R[0][0] > R[2][2]) {
    double s = 2 * std::sqrt(1 + R[0][0] - R[1][1] - R[2][2]);
    w = (R[2][1] - R[1][2]) / s, x = s / 4, y = (R[0][1] + R[1][0]) / s, z = (R[0][2] + R[2][0]) / s;
  } else if (R[1][1] > R[2][2]) {
    double s = 2 * std::sqrt(1 + R[1][1] - R[0][0] - R[2][2]);
    w = (R[0][2] - R[2][0]) / s, x = (R[0][1] + R[1][0]) / s, y = s / 4, z = (R[1][2] + R[2][1]) / s;
  } else {
    double s = 2 * std::sqrt(1 + R[2][2] - R[0][0] - R[1][1]);
    w = (R[1][0] - R[0][1]) / s, x = (R[0][2] + R[2][0]) / s, y = (R[1][2] + R[2][1]) / s, z = s / 4;
  }
  double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (w < 0) n = -n;  // COLMAP keeps qw >= 0
  q = {w / n, x / n, y / n, z / n};
  Vec3f c = c2w.translation();
  for (int i = 0; i < 3; ++i) t[i] = -(R[i][0] * c.x + R[i][1] * c.y + R[i][2] * c.z);
}

}  // namespace iif::scene
