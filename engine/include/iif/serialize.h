// Binary serialisation for values in the disk cache. Little-endian, length-prefixed;
// the Reader bounds-checks everything and throws FormatError instead of reading past the end,
// so a truncated or corrupt cache entry can never crash the process.
#pragma once
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace iif {

struct FormatError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Writer {
 public:
  void bytes(const void* data, size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    buf_.insert(buf_.end(), p, p + size);
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void pod(const T& v) {
    bytes(&v, sizeof(T));
  }
  void str(std::string_view s) {
    pod<uint64_t>(s.size());
    bytes(s.data(), s.size());
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void vec(const std::vector<T>& v) {
    pod<uint64_t>(v.size());
    bytes(v.data(), v.size() * sizeof(T));
  }
  const std::vector<unsigned char>& buffer() const { return buf_; }
  std::vector<unsigned char> take() { return std::move(buf_); }
  void reserve(size_t n) { buf_.reserve(n); }

 private:
  std::vector<unsigned char> buf_;
};

class Reader {
 public:
  Reader(const void* data, size_t size) : p_(static_cast<const unsigned char*>(data)), end_(p_ + size) {}
  explicit Reader(const std::vector<unsigned char>& v) : Reader(v.data(), v.size()) {}

  void bytes(void* out, size_t size) {
    need(size);
    std::memcpy(out, p_, size);
    p_ += size;
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  T pod() {
    T v;
    bytes(&v, sizeof(T));
    return v;
  }
  std::string str() {
    auto n = pod<uint64_t>();
    need(n);
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  std::vector<T> vec() {
    auto n = pod<uint64_t>();
    if (n > remaining() / (sizeof(T) ? sizeof(T) : 1)) throw FormatError("serialised array longer than its buffer");
    std::vector<T> v(n);
    bytes(v.data(), n * sizeof(T));
    return v;
  }
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }
  bool at_end() const { return p_ == end_; }

 private:
  void need(size_t n) const {
    if (n > remaining()) throw FormatError("truncated data: need " + std::to_string(n) + " bytes, have " +
                                           std::to_string(remaining()));
  }
  const unsigned char* p_;
  const unsigned char* end_;
};

}  // namespace iif
