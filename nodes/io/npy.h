// A small, strict reader and writer for NumPy's .npy format (format versions 1.0, 2.0, 3.0).
//
// Supported subset: dtypes float32, float64, uint8, int32, int64 ('<f4' '<f8' '|u1' '<i4' '<i8'
// and their big-endian forms '>f4' ...), C order only. A Fortran-order array, any other dtype, a
// malformed header, a size that disagrees with the shape, or a shape other than the caller
// expects is refused with an NpyError whose message names the file and the problem.
// Used for Image/cam/exposure.npy (shape [N]) and crf.npy (shape [3, 1024]) of docs/method.md §1.3.
#pragma once
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace iif::npy {

struct NpyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class DType { Float32, Float64, UInt8, Int32, Int64 };
const char* to_string(DType t);  // "float32", ...
size_t dtype_size(DType t);

// A decoded array: the values in host byte order, C order, as stored in the file.
struct Array {
  DType dtype = DType::Float32;
  std::vector<int64_t> shape;       // () is a scalar with one element
  std::vector<unsigned char> bytes;  // host-endian, size() == count() * dtype_size(dtype)

  size_t count() const;
  // Every element converted to double / float (integers exactly up to 2^53 / 2^24).
  std::vector<double> as_double() const;
  std::vector<float> as_float() const;
  std::string shape_string() const;  // "(3, 1024)"
};

// Parses an in-memory .npy file; `name` appears in every error message.
Array decode(const unsigned char* data, size_t size, const std::string& name);
// Reads a file; errors name the file (missing, unreadable, malformed).
Array read(const std::filesystem::path& path);

// Shape check: `expected` lists one entry per dimension; -1 accepts any extent.
// Throws NpyError "<file>: shape (3, 512), expected (3, 1024)".
void check_shape(const Array& a, const std::vector<int64_t>& expected, const std::string& name);

// Convenience: read + check shape + convert to float.
std::vector<float> read_float(const std::filesystem::path& path, const std::vector<int64_t>& expected_shape);

// Writing: little-endian, C order, format version 1.0, header padded to 64 bytes like numpy.
// Throws NpyError when `count` (elements at `data`) does not match the shape's product.
std::vector<unsigned char> encode(DType dtype, const std::vector<int64_t>& shape, const void* data, size_t count);
template <class T>
struct dtype_of;
template <> struct dtype_of<float> { static constexpr DType value = DType::Float32; };
template <> struct dtype_of<double> { static constexpr DType value = DType::Float64; };
template <> struct dtype_of<uint8_t> { static constexpr DType value = DType::UInt8; };
template <> struct dtype_of<int32_t> { static constexpr DType value = DType::Int32; };
template <> struct dtype_of<int64_t> { static constexpr DType value = DType::Int64; };

template <class T>
std::vector<unsigned char> encode(const std::vector<int64_t>& shape, const std::vector<T>& values) {
  return encode(dtype_of<T>::value, shape, values.data(), values.size());
}
// Writes atomically (temporary name, then rename); creates parent folders. Throws NpyError
// naming the file when the element count does not match the shape or the write fails.
void write(const std::filesystem::path& path, DType dtype, const std::vector<int64_t>& shape, const void* data,
           size_t count);
template <class T>
void write(const std::filesystem::path& path, const std::vector<int64_t>& shape, const std::vector<T>& values) {
  write(path, dtype_of<T>::value, shape, values.data(), values.size());
}

}  // namespace iif::npy
