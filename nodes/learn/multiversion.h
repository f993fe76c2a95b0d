// IIF_MULTIVERSION: compile a hot function twice, for x86-64-v3 (AVX2 + FMA) and for the
// baseline, and let the loader pick by CPU (GCC function multiversioning). Shipped builds need
// no -march=native, and CI machines without AVX2 still run. Define IIF_NO_MULTIVERSION to turn off.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(IIF_NO_MULTIVERSION)
#define IIF_MULTIVERSION __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define IIF_MULTIVERSION
#endif
