// SPDX-License-Identifier: MIT
// Training's number format (nn/model.h): names, and whether this CPU multiplies bfloat16 natively.
#include "csipos/core/error.h"
#include "csipos/nn/model.h"

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

namespace csipos::nn {

std::string to_string(training_precision precision) {
  switch (precision) {
    case training_precision::automatic: return "auto";
    case training_precision::f32: return "f32";
    case training_precision::bf16: return "bf16";
  }
  return "?";
}

training_precision training_precision_from_string(const std::string& name) {
  if (name == "auto") return training_precision::automatic;
  if (name == "f32") return training_precision::f32;
  if (name == "bf16") return training_precision::bf16;
  raise("unknown precision '{}'; must be auto, f32 or bf16", name);
}

bool cpu_has_native_bf16() {
#if defined(__x86_64__) || defined(__i386__)
  // avx512f through the compiler's check, which also asks the OS whether it saves the AVX-512
  // registers; then CPUID leaf 7: sub-leaf 1 EAX bit 5 is AVX512-BF16, sub-leaf 0 EDX bit 22 AMX-BF16.
  if (!__builtin_cpu_supports("avx512f")) return false;
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (__get_cpuid_count(7, 1, &a, &b, &c, &d) && (a & (1u << 5)) != 0) return true;
  return __get_cpuid_count(7, 0, &a, &b, &c, &d) && (d & (1u << 22)) != 0;
#else
  return false;  // other architectures: f32 until measured there
#endif
}

training_precision resolve(training_precision precision) {
  if (precision != training_precision::automatic) return precision;
  return cpu_has_native_bf16() ? training_precision::bf16 : training_precision::f32;
}

}  // namespace csipos::nn
