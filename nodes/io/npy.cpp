#include "io/npy.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <fstream>
#include <system_error>

namespace iif::npy {
namespace {

[[noreturn]] void fail(const std::string& name, const std::string& what) { throw NpyError(name + ": " + what); }

constexpr unsigned char kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};

// The header is a Python dict literal; numpy writes exactly three keys. We parse it with a
// tiny tokenizer that accepts the literals numpy emits (strings, True/False, int tuples).
struct HeaderParser {
  const std::string& s;
  const std::string& name;
  size_t i = 0;

  void ws() {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) ++i;
  }
  bool peek(char c) {
    ws();
    return i < s.size() && s[i] == c;
  }
  void expect(char c) {
    ws();
    if (i >= s.size() || s[i] != c)
      fail(name, std::string("malformed .npy header (expected '") + c + "' at offset " + std::to_string(i) +
                     "): " + s);
    ++i;
  }
  std::string string_lit() {
    ws();
    if (i >= s.size() || (s[i] != '\'' && s[i] != '"')) fail(name, "malformed .npy header (expected a string): " + s);
    char q = s[i++];
    size_t start = i;
    while (i < s.size() && s[i] != q) ++i;
    if (i >= s.size()) fail(name, "malformed .npy header (unterminated string): " + s);
    return s.substr(start, i++ - start);
  }
  std::string word() {
    ws();
    size_t start = i;
    while (i < s.size() && std::isalnum(static_cast<unsigned char>(s[i]))) ++i;
    return s.substr(start, i - start);
  }
  std::vector<int64_t> shape_tuple() {
    expect('(');
    std::vector<int64_t> shape;
    while (!peek(')')) {
      ws();
      size_t start = i;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
      if (start == i || i - start > 15) fail(name, "malformed .npy header (bad shape entry): " + s);
      shape.push_back(std::stoll(s.substr(start, i - start)));
      if (peek(',')) ++i;
      else if (!peek(')')) fail(name, "malformed .npy header (bad shape tuple): " + s);
    }
    expect(')');
    return shape;
  }
};

bool parse_descr(const std::string& d, DType& t, bool& big_endian) {
  if (d.size() != 3) return false;
  char order = d[0];
  std::string code = d.substr(1);
  if (code == "u1" || code == "b1") {
    if (code == "b1") return false;  // bool is not in our subset
    if (order != '|' && order != '<' && order != '>' && order != '=') return false;
    t = DType::UInt8;
    big_endian = false;
    return true;
  }
  if (order == '<') big_endian = false;
  else if (order == '>') big_endian = true;
  else if (order == '=') big_endian = std::endian::native == std::endian::big;
  else return false;
  if (code == "f4") t = DType::Float32;
  else if (code == "f8") t = DType::Float64;
  else if (code == "i4") t = DType::Int32;
  else if (code == "i8") t = DType::Int64;
  else return false;
  return true;
}

void byteswap_elements(unsigned char* p, size_t count, size_t width) {
  for (size_t k = 0; k < count; ++k, p += width) std::reverse(p, p + width);
}

std::string descr_of(DType t) {
  switch (t) {
    case DType::Float32: return "<f4";
    case DType::Float64: return "<f8";
    case DType::UInt8: return "|u1";
    case DType::Int32: return "<i4";
    case DType::Int64: return "<i8";
  }
  return "?";
}

std::string shape_str(const std::vector<int64_t>& shape) {
  std::string out = "(";
  for (size_t k = 0; k < shape.size(); ++k) {
    if (k) out += ", ";
    out += shape[k] < 0 ? std::string("any") : std::to_string(shape[k]);
  }
  if (shape.size() == 1) out += ",";
  return out + ")";
}

size_t product(const std::vector<int64_t>& shape, const std::string& name) {
  size_t n = 1;
  for (int64_t d : shape) {
    if (d < 0) fail(name, "negative extent in shape " + shape_str(shape));
    if (d != 0 && n > (size_t(1) << 50) / size_t(d)) fail(name, "shape " + shape_str(shape) + " is too large");
    n *= size_t(d);
  }
  return n;
}

template <class T>
T load(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

}  // namespace

const char* to_string(DType t) {
  switch (t) {
    case DType::Float32: return "float32";
    case DType::Float64: return "float64";
    case DType::UInt8: return "uint8";
    case DType::Int32: return "int32";
    case DType::Int64: return "int64";
  }
  return "?";
}

size_t dtype_size(DType t) {
  switch (t) {
    case DType::Float32: return 4;
    case DType::Float64: return 8;
    case DType::UInt8: return 1;
    case DType::Int32: return 4;
    case DType::Int64: return 8;
  }
  return 0;
}

size_t Array::count() const { return product(shape, "npy array"); }
std::string Array::shape_string() const { return shape_str(shape); }

std::vector<double> Array::as_double() const {
  size_t n = count(), w = dtype_size(dtype);
  std::vector<double> out(n);
  const unsigned char* p = bytes.data();
  for (size_t k = 0; k < n; ++k, p += w) {
    switch (dtype) {
      case DType::Float32: out[k] = load<float>(p); break;
      case DType::Float64: out[k] = load<double>(p); break;
      case DType::UInt8: out[k] = *p; break;
      case DType::Int32: out[k] = load<int32_t>(p); break;
      case DType::Int64: out[k] = double(load<int64_t>(p)); break;
    }
  }
  return out;
}

std::vector<float> Array::as_float() const {
  auto d = as_double();
  return std::vector<float>(d.begin(), d.end());
}

Array decode(const unsigned char* data, size_t size, const std::string& name) {
  if (size < 10 || std::memcmp(data, kMagic, 6) != 0) fail(name, "not a .npy file (missing \\x93NUMPY magic)");
  int major = data[6];
  size_t header_len = 0, prefix = 0;
  if (major == 1) {
    header_len = size_t(data[8]) | size_t(data[9]) << 8;
    prefix = 10;
  } else if (major == 2 || major == 3) {
    if (size < 12) fail(name, "truncated .npy header");
    header_len = size_t(data[8]) | size_t(data[9]) << 8 | size_t(data[10]) << 16 | size_t(data[11]) << 24;
    prefix = 12;
  } else {
    fail(name, "unsupported .npy format version " + std::to_string(major) + "." + std::to_string(data[7]));
  }
  if (prefix + header_len > size) fail(name, "truncated .npy header");
  std::string header(reinterpret_cast<const char*>(data + prefix), header_len);

  HeaderParser ps{header, name};
  std::string descr;
  bool have_descr = false, have_order = false, have_shape = false, fortran = false;
  std::vector<int64_t> shape;
  ps.expect('{');
  while (!ps.peek('}')) {
    std::string key = ps.string_lit();
    ps.expect(':');
    if (key == "descr") {
      descr = ps.string_lit();
      have_descr = true;
    } else if (key == "fortran_order") {
      std::string w = ps.word();
      if (w != "True" && w != "False") fail(name, "malformed .npy header (fortran_order is '" + w + "')");
      fortran = w == "True";
      have_order = true;
    } else if (key == "shape") {
      shape = ps.shape_tuple();
      have_shape = true;
    } else {
      fail(name, "unexpected key '" + key + "' in .npy header");
    }
    if (ps.peek(',')) ++ps.i;
    else if (!ps.peek('}')) fail(name, "malformed .npy header: " + header);
  }
  if (!have_descr || !have_order || !have_shape)
    fail(name, "malformed .npy header (needs descr, fortran_order and shape): " + header);
  if (fortran)
    fail(name, "Fortran-order arrays are not supported; save with numpy.ascontiguousarray(a) (C order)");

  Array a;
  bool big = false;
  if (!parse_descr(descr, a.dtype, big))
    fail(name, "unsupported dtype '" + descr + "' (supported: float32, float64, uint8, int32, int64)");
  a.shape = std::move(shape);
  size_t n = product(a.shape, name), w = dtype_size(a.dtype);
  size_t payload = size - prefix - header_len;
  if (payload != n * w)
    fail(name, "data size " + std::to_string(payload) + " bytes does not match shape " + shape_str(a.shape) +
                   " of " + to_string(a.dtype) + " (" + std::to_string(n * w) + " bytes)" +
                   (payload < n * w ? ": file is truncated" : ": trailing bytes"));
  a.bytes.assign(data + prefix + header_len, data + size);
  bool host_big = std::endian::native == std::endian::big;
  if (w > 1 && big != host_big) byteswap_elements(a.bytes.data(), n, w);
  return a;
}

Array read(const std::filesystem::path& path) {
  std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail(name, "file not found");
  if (std::filesystem::is_directory(path, ec)) fail(name, "is a directory, expected a .npy file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(name, "cannot open for reading");
  std::vector<unsigned char> buf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(name, "read error");
  return decode(buf.data(), buf.size(), name);
}

void check_shape(const Array& a, const std::vector<int64_t>& expected, const std::string& name) {
  bool ok = a.shape.size() == expected.size();
  for (size_t k = 0; ok && k < expected.size(); ++k) ok = expected[k] < 0 || expected[k] == a.shape[k];
  if (!ok) fail(name, "shape " + shape_str(a.shape) + ", expected " + shape_str(expected));
}

std::vector<float> read_float(const std::filesystem::path& path, const std::vector<int64_t>& expected_shape) {
  Array a = read(path);
  check_shape(a, expected_shape, path.string());
  return a.as_float();
}

std::vector<unsigned char> encode(DType dtype, const std::vector<int64_t>& shape, const void* data, size_t count) {
  size_t n = product(shape, "npy encode");
  if (n != count)
    throw NpyError("npy encode: " + std::to_string(count) + " values do not fill shape " + shape_str(shape));
  std::string header = "{'descr': '" + descr_of(dtype) + "', 'fortran_order': False, 'shape': " + shape_str(shape) + ", }";
  // numpy pads with spaces so that magic + length + header + '\n' is a multiple of 64.
  size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  std::vector<unsigned char> out(kMagic, kMagic + 6);
  out.push_back(1);
  out.push_back(0);
  out.push_back(static_cast<unsigned char>(header.size() & 0xff));
  out.push_back(static_cast<unsigned char>(header.size() >> 8));
  out.insert(out.end(), header.begin(), header.end());
  size_t w = dtype_size(dtype), start = out.size();
  const auto* p = static_cast<const unsigned char*>(data);
  out.insert(out.end(), p, p + n * w);
  if (std::endian::native == std::endian::big && w > 1) byteswap_elements(out.data() + start, n, w);
  return out;
}

void write(const std::filesystem::path& path, DType dtype, const std::vector<int64_t>& shape, const void* data,
           size_t count) {
  std::vector<unsigned char> bytes;
  try {
    bytes = encode(dtype, shape, data, count);
  } catch (const NpyError& e) {
    fail(path.string(), e.what());
  }
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  auto tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail(path.string(), "cannot open for writing");
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    if (!out) fail(path.string(), "write failed");
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) fail(path.string(), "cannot rename temporary file: " + ec.message());
}

}  // namespace iif::npy
