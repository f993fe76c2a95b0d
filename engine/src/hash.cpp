#include "iif/hash.h"

namespace iif {
namespace {
constexpr uint64_t kM1 = 0xff51afd7ed558ccdull;
constexpr uint64_t kM2 = 0xc4ceb9fe1a85ec53ull;
inline uint64_t rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
inline uint64_t fmix(uint64_t k) {
  k ^= k >> 33;
  k *= kM1;
  k ^= k >> 33;
  k *= kM2;
  k ^= k >> 33;
  return k;
}
}  // namespace

// Two lanes of murmur3-style mixing over 64-bit words, cross-coupled at the end.
void Hasher::block(uint64_t w) {
  uint64_t k1 = w * 0x87c37b91114253d5ull;
  k1 = rotl(k1, 31) * 0x4cf5ad432745937full;
  a_ ^= k1;
  a_ = rotl(a_, 27) + b_;
  a_ = a_ * 5 + 0x52dce729;
  uint64_t k2 = w * 0x4cf5ad432745937full;
  k2 = rotl(k2, 33) * 0x87c37b91114253d5ull;
  b_ ^= k2;
  b_ = rotl(b_, 31) + a_;
  b_ = b_ * 5 + 0x38495ab5;
}

Hasher& Hasher::bytes(const void* data, size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  total_ += size;
  while (size > 0 && tail_len_ != 0) {  // finish a partial word first
    tail_ |= static_cast<uint64_t>(*p++) << (8 * tail_len_);
    --size;
    if (++tail_len_ == 8) {
      block(tail_);
      tail_ = 0;
      tail_len_ = 0;
    }
  }
  while (size >= 8) {
    uint64_t w;
    std::memcpy(&w, p, 8);
    block(w);
    p += 8;
    size -= 8;
  }
  while (size > 0) {
    tail_ |= static_cast<uint64_t>(*p++) << (8 * tail_len_);
    ++tail_len_;
    --size;
  }
  return *this;
}

Hash128 Hasher::finish() const {
  Hasher h = *this;
  if (h.tail_len_ != 0) h.block(h.tail_ ^ (0xa5ull << 56));
  uint64_t a = h.a_ ^ total_, b = h.b_ ^ (total_ * kM1);
  a += b;
  b += a;
  a = fmix(a);
  b = fmix(b);
  a += b;
  b += a;
  return {a, b};
}

std::string Hash128::hex() const {
  static const char* digits = "0123456789abcdef";
  std::string s(32, '0');
  for (int i = 0; i < 16; ++i) {
    s[15 - i] = digits[(hi >> (4 * i)) & 15];
    s[31 - i] = digits[(lo >> (4 * i)) & 15];
  }
  return s;
}

bool Hash128::from_hex(std::string_view text, Hash128& out) {
  if (text.size() != 32) return false;
  uint64_t parts[2] = {0, 0};
  for (int i = 0; i < 32; ++i) {
    char c = text[i];
    int d = (c >= '0' && c <= '9') ? c - '0' : (c >= 'a' && c <= 'f') ? c - 'a' + 10 : -1;
    if (d < 0) return false;
    parts[i / 16] = (parts[i / 16] << 4) | static_cast<uint64_t>(d);
  }
  out = {parts[0], parts[1]};
  return true;
}

}  // namespace iif
