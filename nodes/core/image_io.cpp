#include "core/image_io.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/filesystem.h>

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <unistd.h>

namespace iif {
namespace fs = std::filesystem;
namespace {

std::runtime_error io_error(const fs::path& path, const std::string& what) {
  return std::runtime_error(path.string() + ": " + what);
}

// Unique temporary sibling, so concurrent writers of one file never interleave.
fs::path temp_sibling(const fs::path& path) {
  static std::atomic<uint64_t> counter{0};
  return path.parent_path() /
         (".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++) + "." + path.filename().string());
}

template <class T>
void write_any(const fs::path& path, const ImageT<T>& image, OIIO::TypeDesc in_type,
               const std::vector<ImageAttribute>& attributes = {}) {
  if (image.empty()) throw io_error(path, "refusing to write an empty image");
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path());
  std::string ext = path.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(c));
  OIIO::TypeDesc file_type = OIIO::TypeDesc::UINT8;
  if (ext == ".exr") file_type = OIIO::TypeDesc::HALF;
  else if (ext == ".hdr" || ext == ".tif" || ext == ".tiff") file_type = OIIO::TypeDesc::FLOAT;
  fs::path tmp = temp_sibling(path);
  // OIIO picks the format from the extension; keep the real extension on the temp name.
  fs::path tmp_ext = tmp;
  tmp_ext += ext;
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) throw io_error(path, "no writer for this extension: " + OIIO::geterror());
  OIIO::ImageSpec spec(image.width, image.height, image.channels, file_type);
  if (ext == ".exr") {
    spec.attribute("compression", "zip");
    spec.attribute("DateTime", "");  // else OIIO stamps the write time: identical images would differ in bytes
  }
  if (ext == ".jpg" || ext == ".jpeg") {
    spec.attribute("Compression", "jpeg:100");
    spec.attribute("jpeg:subsampling", "4:4:4");  // full-resolution colour: LDR input, not a preview
  }
  for (const ImageAttribute& a : attributes) {
    // OpenImageIO 2.4 stores EXIF rationals from floats, and turns an exact 1/2^n into inf
    // (measured: 0.5, 0.25, 0.0625 read back as inf, 0.5000005 as 0.5): one ulp off avoids it.
    int e = 0;
    const bool half_power = a.value > 0 && a.value < 1 && std::frexp(a.value, &e) == 0.5f;
    spec.attribute(a.name, half_power ? std::nextafter(a.value, 1.0f) : a.value);
  }
  if (!out->open(tmp_ext.string(), spec)) throw io_error(path, "cannot open for writing: " + out->geterror());
  bool ok;
  if constexpr (std::is_same_v<T, float>) {
    if (file_type == OIIO::TypeDesc::UINT8) {  // clamp + round explicitly: OIIO's float->uint8 conversion differs by version
      std::vector<uint8_t> bytes(image.data.size());
      for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = quantize8(image.data[i]);
      ok = out->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    } else {
      ok = out->write_image(in_type, image.data.data());
    }
  } else {
    ok = out->write_image(in_type, image.data.data());
  }
  if (!ok || !out->close()) {
    std::error_code ec;
    fs::remove(tmp_ext, ec);
    throw io_error(path, "write failed: " + out->geterror());
  }
  fs::rename(tmp_ext, path);
}

std::vector<unsigned char> read_back_and_remove(const fs::path& p) {
  std::vector<unsigned char> bytes(fs::file_size(p));
  FILE* f = std::fopen(p.c_str(), "rb");
  if (!f) throw io_error(p, "cannot reopen encoded temporary file");
  size_t n = std::fread(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  fs::remove(p);
  if (n != bytes.size()) throw io_error(p, "short read of encoded temporary file");
  return bytes;
}

template <class T>
std::vector<unsigned char> encode(const ImageT<T>& image, const char* ext, OIIO::TypeDesc in_type) {
  static std::atomic<uint64_t> counter{0};
  fs::path p = fs::temp_directory_path() /
               ("iif-encode-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ext);
  write_any(p, image, in_type);
  return read_back_and_remove(p);
}

}  // namespace

Image read_image(const fs::path& path) {
  if (!fs::exists(path)) throw io_error(path, "file not found");
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw io_error(path, "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  Image im(spec.width, spec.height, spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, im.data.data()))
    throw io_error(path, "cannot decode image: " + in->geterror());
  in->close();
  return im;
}

ImageU8 read_image_u8(const fs::path& path) {
  if (!fs::exists(path)) throw io_error(path, "file not found");
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw io_error(path, "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.format != OIIO::TypeDesc::UINT8)
    throw io_error(path, std::string("expected an 8-bit image, file holds ") + spec.format.c_str());
  ImageU8 im(spec.width, spec.height, spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, im.data.data()))
    throw io_error(path, "cannot decode image: " + in->geterror());
  in->close();
  return im;
}

void write_image(const fs::path& path, const Image& image) { write_any(path, image, OIIO::TypeDesc::FLOAT); }
void write_image(const fs::path& path, const Image& image, const std::vector<ImageAttribute>& attributes) {
  write_any(path, image, OIIO::TypeDesc::FLOAT, attributes);
}
void write_image_u8(const fs::path& path, const ImageU8& image) { write_any(path, image, OIIO::TypeDesc::UINT8); }

std::vector<unsigned char> encode_png(const Image& image) { return encode(image, ".png", OIIO::TypeDesc::FLOAT); }
std::vector<unsigned char> encode_png_u8(const ImageU8& image) { return encode(image, ".png", OIIO::TypeDesc::UINT8); }
std::vector<unsigned char> encode_exr(const Image& image) { return encode(image, ".exr", OIIO::TypeDesc::FLOAT); }

Image resize_bilinear(const Image& src, int width, int height) {
  if (src.width == width && src.height == height) return src;
  Image dst(width, height, src.channels);
  float sx = float(src.width) / width, sy = float(src.height) / height;
  for (int y = 0; y < height; ++y) {
    float fy = std::clamp((y + 0.5f) * sy - 0.5f, 0.0f, float(src.height - 1));
    int y0 = int(fy), y1 = std::min(y0 + 1, src.height - 1);
    float ty = fy - y0;
    for (int x = 0; x < width; ++x) {
      float fx = std::clamp((x + 0.5f) * sx - 0.5f, 0.0f, float(src.width - 1));
      int x0 = int(fx), x1 = std::min(x0 + 1, src.width - 1);
      float tx = fx - x0;
      for (int c = 0; c < src.channels; ++c) {
        float a = src.at(x0, y0, c) * (1 - tx) + src.at(x1, y0, c) * tx;
        float b = src.at(x0, y1, c) * (1 - tx) + src.at(x1, y1, c) * tx;
        dst.at(x, y, c) = a * (1 - ty) + b * ty;
      }
    }
  }
  return dst;
}

}  // namespace iif
