// Image files through OpenImageIO. Every failure throws std::runtime_error naming the file.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"

namespace iif {

// Reads any format OIIO knows. 8-bit files are returned as value/255 (no gamma: the published
// candidate and LDR layouts store linear-coded bytes); float files as stored.
Image read_image(const std::filesystem::path& path);
ImageU8 read_image_u8(const std::filesystem::path& path);  // 8-bit files only, bytes as stored

// Writes by extension: .exr (half float), .png and .jpg (8-bit, value clamped to [0,1], x255, rounded).
// Creates parent folders. Writes to a temporary name and renames, so readers never see a half file.
void write_image(const std::filesystem::path& path, const Image& image);
void write_image_u8(const std::filesystem::path& path, const ImageU8& image);

// A metadata field to store with an image (e.g. "ExposureTime", which JPEG keeps as EXIF).
struct ImageAttribute {
  std::string name;
  float value = 0;
};
// As write_image, with the fields; .jpg is written at quality 100.
void write_image(const std::filesystem::path& path, const Image& image, const std::vector<ImageAttribute>& attributes);

// In-memory PNG / EXR encodings (for FileSet outputs).
std::vector<unsigned char> encode_png(const Image& image);
std::vector<unsigned char> encode_png_u8(const ImageU8& image);
std::vector<unsigned char> encode_exr(const Image& image);

// Bilinear resize (for candidates at another resolution than the view).
Image resize_bilinear(const Image& image, int width, int height);

inline uint8_t quantize8(float v) {
  v = v < 0 ? 0 : (v > 1 ? 1 : v);
  return static_cast<uint8_t>(v * 255.0f + 0.5f);
}

}  // namespace iif
