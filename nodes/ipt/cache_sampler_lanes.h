// The SIMD lane types the wide cache sampler (cache_sampler_wide.inc) is written against: the
// same small set of float/int operations at 4 lanes (SSE2) and 8 lanes (AVX2). Each operation is
// one intrinsic (no FMA, no reassociation), so every width computes the scalar sampler's
// values bit for bit. Lanes8 is compiled for the AVX2 target only; cache_sampler.cpp calls it
// where the CPU has AVX2.
#pragma once
#if defined(__SSE2__)
#include <emmintrin.h>
#define IIF_CACHE_SSE 1
#endif
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#include <immintrin.h>
#define IIF_CACHE_AVX2 1
#endif

namespace iif::ipt {

#if defined(IIF_CACHE_SSE)
struct Lanes4 {
  static constexpr int N = 4;
  using F = __m128;
  using I = __m128i;
  static F splat(float v) { return _mm_set1_ps(v); }
  static F zero() { return _mm_setzero_ps(); }
  static F load(const float* p) { return _mm_load_ps(p); }
  static void store(float* p, F a) { _mm_store_ps(p, a); }
  static F add(F a, F b) { return _mm_add_ps(a, b); }
  static F sub(F a, F b) { return _mm_sub_ps(a, b); }
  static F mul(F a, F b) { return _mm_mul_ps(a, b); }
  static F div(F a, F b) { return _mm_div_ps(a, b); }
  static F sqrt(F a) { return _mm_sqrt_ps(a); }
  static F max(F a, F b) { return _mm_max_ps(a, b); }
  // Bit mask of the lanes where a, b and c are all > 0.
  static int all_positive(F a, F b, F c) {
    const F z = zero();
    return _mm_movemask_ps(_mm_and_ps(_mm_and_ps(_mm_cmpgt_ps(a, z), _mm_cmpgt_ps(b, z)), _mm_cmpgt_ps(c, z)));
  }
  static I truncate(F a) { return _mm_cvttps_epi32(a); }
  static F to_float(I a) { return _mm_cvtepi32_ps(a); }
  static I and_int(I a, int b) { return _mm_and_si128(a, _mm_set1_epi32(b)); }
  static I add_int(I a, int b) { return _mm_add_epi32(a, _mm_set1_epi32(b)); }
  static I shift_left_30(I a) { return _mm_slli_epi32(a, 30); }
  // All-ones lanes where the integer lane is odd.
  static F odd(I a) { return _mm_castsi128_ps(_mm_cmpeq_epi32(and_int(a, 1), _mm_set1_epi32(1))); }
  // mask ? a : b per lane (mask lanes all ones or all zeros).
  static F select(F mask, F a, F b) { return _mm_or_ps(_mm_and_ps(mask, a), _mm_andnot_ps(mask, b)); }
  static F xor_bits(F a, I bits) { return _mm_xor_ps(a, _mm_castsi128_ps(bits)); }
};
#endif

#if defined(IIF_CACHE_AVX2)
#pragma GCC push_options
#pragma GCC target("avx2")
struct Lanes8 {
  static constexpr int N = 8;
  using F = __m256;
  using I = __m256i;
  static F splat(float v) { return _mm256_set1_ps(v); }
  static F zero() { return _mm256_setzero_ps(); }
  static F load(const float* p) { return _mm256_load_ps(p); }
  static void store(float* p, F a) { _mm256_store_ps(p, a); }
  static F add(F a, F b) { return _mm256_add_ps(a, b); }
  static F sub(F a, F b) { return _mm256_sub_ps(a, b); }
  static F mul(F a, F b) { return _mm256_mul_ps(a, b); }
  static F div(F a, F b) { return _mm256_div_ps(a, b); }
  static F sqrt(F a) { return _mm256_sqrt_ps(a); }
  static F max(F a, F b) { return _mm256_max_ps(a, b); }
  static int all_positive(F a, F b, F c) {
    const F z = zero();
    return _mm256_movemask_ps(
        _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(a, z, _CMP_GT_OQ), _mm256_cmp_ps(b, z, _CMP_GT_OQ)), _mm256_cmp_ps(c, z, _CMP_GT_OQ)));
  }
  static I truncate(F a) { return _mm256_cvttps_epi32(a); }
  static F to_float(I a) { return _mm256_cvtepi32_ps(a); }
  static I and_int(I a, int b) { return _mm256_and_si256(a, _mm256_set1_epi32(b)); }
  static I add_int(I a, int b) { return _mm256_add_epi32(a, _mm256_set1_epi32(b)); }
  static I shift_left_30(I a) { return _mm256_slli_epi32(a, 30); }
  static F odd(I a) { return _mm256_castsi256_ps(_mm256_cmpeq_epi32(and_int(a, 1), _mm256_set1_epi32(1))); }
  static F select(F mask, F a, F b) { return _mm256_blendv_ps(b, a, mask); }
  static F xor_bits(F a, I bits) { return _mm256_xor_ps(a, _mm256_castsi256_ps(bits)); }
};
#pragma GCC pop_options
#endif

}  // namespace iif::ipt
