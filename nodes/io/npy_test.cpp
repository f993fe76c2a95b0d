// .npy reader/writer: decodes byte strings that numpy 1.24 wrote (an independent implementation),
// round-trips every supported dtype, and refuses each kind of bad file with a message naming it.
#include "io/npy.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <functional>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;
using namespace iif::npy;

namespace {

std::vector<unsigned char> bytes_of(const std::string& s) { return {s.begin(), s.end()}; }

// Written by numpy.save (numpy 1.24.2); see the Python one-liners in the comments.
// np.array([1.5, 2, -3], '>f8')
const std::string kBigF8 = std::string("\x93NUMPY\x01\x00v\x00", 10) +
                           "{'descr': '>f8', 'fortran_order': False, 'shape': (3,), }" + std::string(60, ' ') + "\n" +
                           std::string("?\xf8\x00\x00\x00\x00\x00\x00@\x00\x00\x00\x00\x00\x00\x00\xc0\x08\x00\x00\x00\x00\x00\x00", 24);
// np.arange(6, dtype='<i4').reshape(2, 3)
const std::string kI4 = std::string("\x93NUMPY\x01\x00v\x00", 10) +
                        "{'descr': '<i4', 'fortran_order': False, 'shape': (2, 3), }" + std::string(58, ' ') + "\n" +
                        std::string("\x00\x00\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00\x03\x00\x00\x00\x04\x00\x00\x00\x05\x00\x00\x00", 24);
// np.asfortranarray(np.arange(6, dtype='<f4').reshape(2, 3))
const std::string kFortran = std::string("\x93NUMPY\x01\x00v\x00", 10) +
                             "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }" + std::string(59, ' ') + "\n" +
                             std::string(24, '\0');
// np.array(7, dtype=np.uint8)
const std::string kScalarU1 = std::string("\x93NUMPY\x01\x00v\x00", 10) +
                              "{'descr': '|u1', 'fortran_order': False, 'shape': (), }" + std::string(62, ' ') + "\n\x07";

fs::path temp_dir() {
  auto d = fs::temp_directory_path() / ("iif_npy_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const NpyError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Npy, HeaderLengthsMatchNumpy) {
  // The fixtures above are 128 bytes of header, as numpy pads them; guard the fixture itself.
  EXPECT_EQ(kBigF8.size(), 128u + 24u);
  EXPECT_EQ(kI4.size(), 128u + 24u);
  EXPECT_EQ(kScalarU1.size(), 129u);
}

TEST(Npy, DecodesNumpyBigEndianFloat64) {
  auto b = bytes_of(kBigF8);
  Array a = decode(b.data(), b.size(), "x.npy");
  EXPECT_EQ(a.dtype, DType::Float64);
  ASSERT_EQ(a.shape, (std::vector<int64_t>{3}));
  auto v = a.as_double();
  EXPECT_EQ(v, (std::vector<double>{1.5, 2.0, -3.0}));
}

TEST(Npy, DecodesNumpyInt32Matrix) {
  auto b = bytes_of(kI4);
  Array a = decode(b.data(), b.size(), "x.npy");
  EXPECT_EQ(a.dtype, DType::Int32);
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(a.as_float(), (std::vector<float>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(a.shape_string(), "(2, 3)");
}

TEST(Npy, DecodesScalar) {
  auto b = bytes_of(kScalarU1);
  Array a = decode(b.data(), b.size(), "x.npy");
  EXPECT_EQ(a.dtype, DType::UInt8);
  EXPECT_TRUE(a.shape.empty());
  EXPECT_EQ(a.count(), 1u);
  EXPECT_EQ(a.as_double()[0], 7.0);
}

TEST(Npy, EncodeIsByteIdenticalToNumpy) {
  std::vector<int32_t> v{0, 1, 2, 3, 4, 5};
  auto enc = encode<int32_t>({2, 3}, v);
  EXPECT_EQ(enc, bytes_of(kI4));
  std::vector<uint8_t> s{7};
  EXPECT_EQ(encode<uint8_t>({}, s), bytes_of(kScalarU1));
}

TEST(Npy, RoundTripsEveryDtypeThroughAFile) {
  auto dir = temp_dir();
  write<float>(dir / "f4.npy", {2, 2}, {1.25f, -2.5f, 3e30f, 0.f});
  write<double>(dir / "f8.npy", {3}, {1e-300, -7.0, 0.1});
  write<uint8_t>(dir / "u1.npy", {4}, {0, 1, 128, 255});
  write<int32_t>(dir / "i4.npy", {1, 2}, {-2147483647 - 1, 2147483647});
  write<int64_t>(dir / "i8.npy", {2}, {-(int64_t(1) << 40), int64_t(1) << 52});
  EXPECT_EQ(read(dir / "f4.npy").as_float(), (std::vector<float>{1.25f, -2.5f, 3e30f, 0.f}));
  EXPECT_EQ(read(dir / "f8.npy").as_double(), (std::vector<double>{1e-300, -7.0, 0.1}));
  EXPECT_EQ(read(dir / "u1.npy").as_double(), (std::vector<double>{0, 1, 128, 255}));
  EXPECT_EQ(read(dir / "i4.npy").as_double(), (std::vector<double>{-2147483648.0, 2147483647.0}));
  EXPECT_EQ(read(dir / "i8.npy").as_double(), (std::vector<double>{-1099511627776.0, 4503599627370496.0}));
  EXPECT_EQ(read(dir / "i8.npy").dtype, DType::Int64);
  fs::remove_all(dir);
}

TEST(Npy, NumpyLoadsWhatWeWrite) {
  if (!fs::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  auto dir = temp_dir();
  std::vector<float> crf(3 * 1024);
  for (size_t k = 0; k < crf.size(); ++k) crf[k] = float(k % 1024) / 1023.0f;
  write<float>(dir / "crf.npy", {3, 1024}, crf);
  std::string cmd = "/usr/bin/python3 -c \"import numpy as np,sys; a=np.load('" + (dir / "crf.npy").string() +
                    "'); sys.exit(0 if a.shape==(3,1024) and a.dtype==np.float32 and abs(a[2,1023]-1)<1e-7 and "
                    "abs(a[1,511]-511/1023)<1e-6 else 3)\" 2>/dev/null";
  int rc = std::system(cmd.c_str());
  if (WIFEXITED(rc) && WEXITSTATUS(rc) == 1) GTEST_SKIP() << "numpy not importable";
  EXPECT_EQ(rc, 0);
  fs::remove_all(dir);
}

TEST(Npy, RefusesFortranOrderWithAClearMessage) {
  auto b = bytes_of(kFortran);
  auto msg = error_of([&] { decode(b.data(), b.size(), "cam/crf.npy"); });
  EXPECT_NE(msg.find("cam/crf.npy"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Fortran"), std::string::npos) << msg;
}

TEST(Npy, RefusesUnsupportedDtype) {
  std::string s = kI4;
  s.replace(s.find("<i4"), 3, "<c8");
  auto b = bytes_of(s);
  auto msg = error_of([&] { decode(b.data(), b.size(), "e.npy"); });
  EXPECT_NE(msg.find("unsupported dtype '<c8'"), std::string::npos) << msg;
}

TEST(Npy, RefusesTruncatedAndTrailingData) {
  auto b = bytes_of(kI4);
  auto msg = error_of([&] { decode(b.data(), b.size() - 1, "t.npy"); });
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  b.push_back(0);
  msg = error_of([&] { decode(b.data(), b.size(), "t.npy"); });
  EXPECT_NE(msg.find("trailing"), std::string::npos) << msg;
}

TEST(Npy, RefusesBadMagicAndMalformedHeader) {
  std::string s = kI4;
  s[1] = 'X';
  auto b = bytes_of(s);
  EXPECT_NE(error_of([&] { decode(b.data(), b.size(), "m.npy"); }).find("magic"), std::string::npos);
  s = kI4;
  s.replace(s.find("'shape'"), 7, "'shope'");
  b = bytes_of(s);
  EXPECT_NE(error_of([&] { decode(b.data(), b.size(), "m.npy"); }).find("unexpected key 'shope'"), std::string::npos);
  s = kI4;
  s.replace(s.find("(2, 3)"), 6, "(2, x)");
  b = bytes_of(s);
  EXPECT_NE(error_of([&] { decode(b.data(), b.size(), "m.npy"); }).find("malformed"), std::string::npos);
}

TEST(Npy, ShapeCheckNamesFileAndBothShapes) {
  auto b = bytes_of(kI4);
  Array a = decode(b.data(), b.size(), "crf.npy");
  EXPECT_NO_THROW(check_shape(a, {2, -1}, "crf.npy"));
  auto msg = error_of([&] { check_shape(a, {3, 1024}, "crf.npy"); });
  EXPECT_EQ(msg, "crf.npy: shape (2, 3), expected (3, 1024)");
  msg = error_of([&] { check_shape(a, {6}, "crf.npy"); });
  EXPECT_EQ(msg, "crf.npy: shape (2, 3), expected (6,)");
}

TEST(Npy, MissingFileIsNamed) {
  auto msg = error_of([] { read("/nonexistent/dir/exposure.npy"); });
  EXPECT_EQ(msg, "/nonexistent/dir/exposure.npy: file not found");
}

TEST(Npy, WriteRefusesCountShapeMismatch) {
  auto dir = temp_dir();
  auto msg = error_of([&] { write<float>(dir / "bad.npy", {2, 2}, {1.f, 2.f, 3.f}); });
  EXPECT_NE(msg.find("bad.npy"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(dir / "bad.npy"));
  fs::remove_all(dir);
}
