// An std::allocator stand-in for large, randomly accessed tables (the SLF's hash table): blocks
// of 2 MiB or more are 2 MiB aligned and advised as transparent huge pages (Linux
// madvise(MADV_HUGEPAGE), effective when THP is in "madvise" or "always" mode), so a random
// lookup costs one cache miss instead of a cache miss plus a page walk: with 4 KiB pages a
// table of tens of MiB spans more pages than the TLB holds. Smaller blocks, or systems without
// madvise, fall back to plain aligned allocation; the contents are the same either way.
#pragma once
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace iif::ipt {

template <typename T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() = default;
  template <typename U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  static constexpr size_t kHuge = size_t(2) << 20;

  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes < kHuge) {
      void* p = ::operator new(bytes, std::align_val_t(alignof(T) > 64 ? alignof(T) : 64));
      return static_cast<T*>(p);
    }
    const size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
    void* p = std::aligned_alloc(kHuge, rounded);
    if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    madvise(p, rounded, MADV_HUGEPAGE);  // advisory: failure only costs speed
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t n) noexcept {
    if (n * sizeof(T) < kHuge)
      ::operator delete(p, std::align_val_t(alignof(T) > 64 ? alignof(T) : 64));
    else
      std::free(p);
  }
  template <typename U>
  bool operator==(const HugePageAllocator<U>&) const noexcept { return true; }
};

}  // namespace iif::ipt
