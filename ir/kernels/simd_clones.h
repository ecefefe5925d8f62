// NEUROTILE_SIMD_CLONES before a function compiles it twice, for AVX2 and for any x86-64, and
// the loader picks the one the CPU runs (GCC function multi-versioning), so the build needs no
// -march flag. Only for kernels whose results cannot depend on the clone: integer arithmetic, and
// float loops of correctly rounded operations without multiplies (no contraction into FMA).
// ThreadSanitizer cannot run the loader's resolvers, and other targets have no AVX2: there
// the functions are compiled once.
#pragma once

#if defined(__x86_64__) && !defined(__SANITIZE_THREAD__)
#define NEUROTILE_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define NEUROTILE_SIMD_CLONES
#endif
