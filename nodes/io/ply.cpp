#include "io/ply.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace iif::ply {
namespace {

[[noreturn]] void fail(const std::string& name, const std::string& what) { throw PlyError(name + ": " + what); }

enum class Scalar { I8, U8, I16, U16, I32, U32, F32, F64 };

bool parse_scalar(const std::string& s, Scalar& t) {
  static const std::pair<const char*, Scalar> kNames[] = {
      {"char", Scalar::I8},     {"int8", Scalar::I8},     {"uchar", Scalar::U8},   {"uint8", Scalar::U8},
      {"short", Scalar::I16},   {"int16", Scalar::I16},   {"ushort", Scalar::U16}, {"uint16", Scalar::U16},
      {"int", Scalar::I32},     {"int32", Scalar::I32},   {"uint", Scalar::U32},   {"uint32", Scalar::U32},
      {"float", Scalar::F32},   {"float32", Scalar::F32}, {"double", Scalar::F64}, {"float64", Scalar::F64}};
  for (auto& [n, v] : kNames)
    if (s == n) {
      t = v;
      return true;
    }
  return false;
}

size_t scalar_size(Scalar t) {
  switch (t) {
    case Scalar::I8: case Scalar::U8: return 1;
    case Scalar::I16: case Scalar::U16: return 2;
    case Scalar::I32: case Scalar::U32: case Scalar::F32: return 4;
    case Scalar::F64: return 8;
  }
  return 0;
}

bool is_integer(Scalar t) { return t != Scalar::F32 && t != Scalar::F64; }

struct Property {
  std::string name;
  Scalar type = Scalar::F32;
  bool is_list = false;
  Scalar count_type = Scalar::U8;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> props;
};

// Sequential value source over the body, ASCII tokens or binary scalars.
class Body {
 public:
  Body(const unsigned char* p, const unsigned char* end, Format f, const std::string& name)
      : p_(p), end_(end), format_(f), name_(name) {}

  double next(Scalar t, const char* what) {
    if (format_ == Format::Ascii) return next_ascii(t, what);
    size_t n = scalar_size(t);
    if (size_t(end_ - p_) < n) fail(name_, std::string("file is truncated (while reading ") + what + ")");
    unsigned char b[8];
    std::memcpy(b, p_, n);
    p_ += n;
    bool file_big = format_ == Format::BinaryBigEndian;
    if (n > 1 && file_big != (std::endian::native == std::endian::big)) std::reverse(b, b + n);
    switch (t) {
      case Scalar::I8: return double(static_cast<int8_t>(b[0]));
      case Scalar::U8: return double(b[0]);
      case Scalar::I16: { int16_t v; std::memcpy(&v, b, 2); return v; }
      case Scalar::U16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
      case Scalar::I32: { int32_t v; std::memcpy(&v, b, 4); return v; }
      case Scalar::U32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
      case Scalar::F32: { float v; std::memcpy(&v, b, 4); return v; }
      case Scalar::F64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0;
  }
  bool at_end_ignoring_space() const {
    const unsigned char* q = p_;
    if (format_ != Format::Ascii) return q == end_;
    while (q < end_ && std::isspace(*q)) ++q;
    return q == end_;
  }

 private:
  double next_ascii(Scalar t, const char* what) {
    while (p_ < end_ && std::isspace(*p_)) ++p_;
    const unsigned char* start = p_;
    while (p_ < end_ && !std::isspace(*p_)) ++p_;
    if (start == p_) fail(name_, std::string("file is truncated (while reading ") + what + ")");
    std::string tok(reinterpret_cast<const char*>(start), size_t(p_ - start));
    const char* b = tok.data();
    const char* e = b + tok.size();
    if (is_integer(t)) {
      long long v = 0;
      auto r = std::from_chars(b, e, v);
      if (r.ec != std::errc() || r.ptr != e) fail(name_, "bad integer '" + tok + "' (while reading " + what + ")");
      return double(v);
    }
    // from_chars for double is in libstdc++ 11+; strtod accepts "nan"/"inf" the same way.
    char* stop = nullptr;
    double v = std::strtod(tok.c_str(), &stop);
    if (stop != tok.c_str() + tok.size()) fail(name_, "bad number '" + tok + "' (while reading " + what + ")");
    return v;
  }

  const unsigned char* p_;
  const unsigned char* end_;
  Format format_;
  const std::string& name_;
};

}  // namespace

PlyMesh decode(const unsigned char* data, size_t size, const std::string& name) {
  // Header: lines up to "end_header\n" (or "\r\n").
  const char* text = reinterpret_cast<const char*>(data);
  std::string_view all(text, size);
  if (size < 4 || all.substr(0, 3) != "ply") fail(name, "not a PLY file (first line is not 'ply')");
  size_t hdr_end = all.find("\nend_header");
  if (hdr_end == std::string_view::npos) fail(name, "PLY header has no 'end_header'");
  ++hdr_end;
  size_t body = hdr_end + 10;
  if (body < size && data[body] == '\r') ++body;
  if (body < size && data[body] == '\n') ++body;
  else if (body < size) fail(name, "PLY 'end_header' is not followed by a newline");

  PlyMesh mesh;
  std::vector<Element> elements;
  bool have_format = false;
  std::istringstream hs{std::string(all.substr(0, hdr_end))};
  std::string line;
  int line_no = 0;
  while (std::getline(hs, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    auto where = [&] { return " (header line " + std::to_string(line_no) + ": '" + line + "')"; };
    if (kw.empty() || kw == "comment" || kw == "obj_info" || (line_no == 1 && kw == "ply")) continue;
    if (kw == "format") {
      std::string f, ver;
      ls >> f >> ver;
      if (f == "ascii") mesh.format = Format::Ascii;
      else if (f == "binary_little_endian") mesh.format = Format::BinaryLittleEndian;
      else if (f == "binary_big_endian") mesh.format = Format::BinaryBigEndian;
      else fail(name, "unknown PLY format '" + f + "'" + where());
      if (ver != "1.0") fail(name, "unsupported PLY version '" + ver + "'" + where());
      have_format = true;
    } else if (kw == "element") {
      Element e;
      long long count = -1;
      ls >> e.name >> count;
      if (e.name.empty() || count < 0 || ls.fail()) fail(name, "bad element line" + where());
      e.count = size_t(count);
      elements.push_back(std::move(e));
    } else if (kw == "property") {
      if (elements.empty()) fail(name, "property before any element" + where());
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        if (!parse_scalar(ct, p.count_type) || !is_integer(p.count_type) || !parse_scalar(it, p.type))
          fail(name, "bad list property types" + where());
      } else {
        ls >> p.name;
        if (!parse_scalar(t, p.type)) fail(name, "unknown property type '" + t + "'" + where());
      }
      if (p.name.empty()) fail(name, "property without a name" + where());
      elements.back().props.push_back(p);
    } else {
      fail(name, "unknown PLY header keyword '" + kw + "'" + where());
    }
  }
  if (!have_format) fail(name, "PLY header has no 'format' line");

  Body in(data + body, data + size, mesh.format, name);
  bool seen_vertex = false;
  for (const Element& e : elements) {
    if (e.name == "vertex") {
      seen_vertex = true;
      int ix = -1, iy = -1, iz = -1;
      for (size_t k = 0; k < e.props.size(); ++k) {
        if (e.props[k].is_list) continue;
        if (e.props[k].name == "x") ix = int(k);
        if (e.props[k].name == "y") iy = int(k);
        if (e.props[k].name == "z") iz = int(k);
      }
      if (ix < 0 || iy < 0 || iz < 0) fail(name, "vertex element lacks x, y, z properties");
      if (e.count > (size_t(1) << 31)) fail(name, "vertex count " + std::to_string(e.count) + " is too large");
      mesh.positions.resize(e.count);
      for (size_t v = 0; v < e.count; ++v) {
        for (size_t k = 0; k < e.props.size(); ++k) {
          const Property& p = e.props[k];
          if (p.is_list) {
            double n = in.next(p.count_type, "vertex list length");
            for (long long j = 0; j < (long long)n; ++j) in.next(p.type, "vertex list");
            continue;
          }
          double val = in.next(p.type, "vertex");
          if (int(k) == ix) mesh.positions[v][0] = float(val);
          if (int(k) == iy) mesh.positions[v][1] = float(val);
          if (int(k) == iz) mesh.positions[v][2] = float(val);
        }
      }
    } else if (e.name == "face") {
      int ii = -1;
      for (size_t k = 0; k < e.props.size(); ++k)
        if (e.props[k].is_list && (e.props[k].name == "vertex_indices" || e.props[k].name == "vertex_index")) ii = int(k);
      if (ii < 0) fail(name, "face element lacks a 'vertex_indices' list property");
      if (!seen_vertex) fail(name, "face element comes before the vertex element");
      mesh.face_count = e.count;
      for (const Property& p : e.props)
        if (!p.is_list) mesh.face_properties[p.name].resize(e.count);
      std::vector<uint32_t> poly;
      for (size_t f = 0; f < e.count; ++f) {
        for (size_t k = 0; k < e.props.size(); ++k) {
          const Property& p = e.props[k];
          if (!p.is_list) {
            mesh.face_properties[p.name][f] = in.next(p.type, "face property");
            continue;
          }
          double n = in.next(p.count_type, "face list length");
          if (n < 0 || n > 1e6) fail(name, "face " + std::to_string(f) + " has a bad vertex count " + std::to_string(n));
          poly.clear();
          for (long long j = 0; j < (long long)n; ++j) {
            double idx = in.next(p.type, "face vertex index");
            if (int(k) != ii) continue;
            if (!(idx >= 0 && idx < double(mesh.positions.size())) || idx != std::floor(idx))
              fail(name, "face " + std::to_string(f) + " references vertex " + std::to_string((long long)idx) +
                             ", but the file has " + std::to_string(mesh.positions.size()) + " vertices");
            poly.push_back(uint32_t(idx));
          }
          if (int(k) != ii) continue;
          if (poly.size() < 3) fail(name, "face " + std::to_string(f) + " has " + std::to_string(poly.size()) + " vertices (needs 3 or more)");
          for (size_t j = 1; j + 1 < poly.size(); ++j) {
            mesh.triangles.push_back({poly[0], poly[j], poly[j + 1]});
            mesh.triangle_face.push_back(uint32_t(f));
          }
        }
      }
    } else {
      for (size_t r = 0; r < e.count; ++r)
        for (const Property& p : e.props) {
          if (p.is_list) {
            double n = in.next(p.count_type, e.name.c_str());
            for (long long j = 0; j < (long long)n; ++j) in.next(p.type, e.name.c_str());
          } else {
            in.next(p.type, e.name.c_str());
          }
        }
    }
  }
  if (!seen_vertex) fail(name, "PLY file has no vertex element");
  if (!in.at_end_ignoring_space()) fail(name, "trailing data after the last PLY element");
  return mesh;
}

PlyMesh read(const std::filesystem::path& path) {
  std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail(name, "file not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(name, "cannot open for reading");
  std::vector<unsigned char> buf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(name, "read error");
  return decode(buf.data(), buf.size(), name);
}

void write(const std::filesystem::path& path, Format format, const std::vector<std::array<float, 3>>& positions,
           const std::vector<std::array<uint32_t, 3>>& triangles,
           const std::map<std::string, std::vector<int32_t>>& face_int_properties) {
  for (auto& [n, v] : face_int_properties)
    if (v.size() != triangles.size())
      fail(path.string(), "face property '" + n + "' has " + std::to_string(v.size()) + " values for " +
                              std::to_string(triangles.size()) + " faces");
  std::string out = "ply\nformat ";
  out += format == Format::Ascii ? "ascii" : format == Format::BinaryLittleEndian ? "binary_little_endian" : "binary_big_endian";
  out += " 1.0\ncomment written by iif\nelement vertex " + std::to_string(positions.size()) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(triangles.size()) +
         "\nproperty list uchar int vertex_indices\n";
  for (auto& [n, v] : face_int_properties) out += "property int " + n + "\n";
  out += "end_header\n";
  bool swap = (format == Format::BinaryBigEndian) != (std::endian::native == std::endian::big);
  auto put = [&](const void* p, size_t n) {
    unsigned char b[8];
    std::memcpy(b, p, n);
    if (swap) std::reverse(b, b + n);
    out.append(reinterpret_cast<const char*>(b), n);
  };
  char buf[64];
  for (const auto& p : positions) {
    if (format == Format::Ascii) {
      std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", p[0], p[1], p[2]);
      out += buf;
    } else {
      for (float c : p) put(&c, 4);
    }
  }
  for (size_t f = 0; f < triangles.size(); ++f) {
    if (format == Format::Ascii) {
      std::snprintf(buf, sizeof buf, "3 %u %u %u", triangles[f][0], triangles[f][1], triangles[f][2]);
      out += buf;
      for (auto& [n, v] : face_int_properties) {
        std::snprintf(buf, sizeof buf, " %d", v[f]);
        out += buf;
      }
      out.push_back('\n');
    } else {
      out.push_back(3);
      for (uint32_t i : triangles[f]) {
        int32_t s = int32_t(i);
        put(&s, 4);
      }
      for (auto& [n, v] : face_int_properties) put(&v[f], 4);
    }
  }
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  auto tmp = path;
  tmp += ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) fail(path.string(), "cannot open for writing");
    f.write(out.data(), std::streamsize(out.size()));
    if (!f) fail(path.string(), "write failed");
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) fail(path.string(), "cannot rename temporary file: " + ec.message());
}

}  // namespace iif::ply
