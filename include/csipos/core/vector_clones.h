// SPDX-License-Identifier: MIT
// CSIPOS_VECTOR_CLONES before a hot loop's function builds it twice (GCC/Clang function
// multiversioning): for AVX2 and for the x86-64 baseline the build targets, the CPU choosing one
// when the program loads. The binary stays portable and an AVX2 machine runs 8 floats per
// instruction instead of 4. Neither copy contracts into FMA, so both round alike: the results do
// not depend on the machine.
#pragma once

#if defined(__x86_64__) && defined(__gnu_linux__) && !defined(CSIPOS_NO_VECTOR_CLONES)
#define CSIPOS_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define CSIPOS_VECTOR_CLONES
#endif
