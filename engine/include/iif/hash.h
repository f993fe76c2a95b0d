// Content hashing for values and cache keys: a fast, seedless 128-bit hash.
// Not cryptographic; collisions matter only as cache keys, where 128 bits suffice.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

namespace iif {

struct Hash128 {
  uint64_t hi = 0, lo = 0;
  std::string hex() const;                      // 32 lowercase hex digits
  static bool from_hex(std::string_view text, Hash128& out);
  bool is_zero() const { return hi == 0 && lo == 0; }
  friend bool operator==(const Hash128&, const Hash128&) = default;
  friend auto operator<=>(const Hash128&, const Hash128&) = default;
};

// Incremental hasher. Feed bytes in any chunking; the result depends only on the
// concatenated byte stream and is identical across runs and machines (little-endian).
class Hasher {
 public:
  Hasher& bytes(const void* data, size_t size);
  Hasher& str(std::string_view s) {  // length-prefixed so that ("ab","c") != ("a","bc")
    pod(static_cast<uint64_t>(s.size()));
    return bytes(s.data(), s.size());
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  Hasher& pod(const T& v) {
    return bytes(&v, sizeof(T));
  }
  Hasher& hash(const Hash128& h) { return pod(h.hi).pod(h.lo); }
  Hash128 finish() const;

 private:
  void block(uint64_t w);
  uint64_t a_ = 0x9e3779b97f4a7c15ull, b_ = 0xc2b2ae3d27d4eb4full;
  uint64_t total_ = 0;
  uint64_t tail_ = 0;
  unsigned tail_len_ = 0;
};

inline Hash128 hash_bytes(const void* data, size_t size) { return Hasher().bytes(data, size).finish(); }
inline Hash128 hash_string(std::string_view s) { return Hasher().str(s).finish(); }

}  // namespace iif

template <>
struct std::hash<iif::Hash128> {
  size_t operator()(const iif::Hash128& h) const noexcept { return static_cast<size_t>(h.lo ^ h.hi); }
};
