// CPU feature detection for run-time dispatch.
#include "gimbal/core/cpu.hpp"

#include <cstdlib>

namespace gimbal {

const char* ToString(SimdLevel level) {
  switch (level) {
    case SimdLevel::Scalar:
      return "scalar";
    case SimdLevel::SSE2:
      return "sse2";
    case SimdLevel::AVX2:
      return "avx2";
    case SimdLevel::AVX512:
      return "avx512";
  }
  return "?";
}

std::optional<SimdLevel> ParseSimdLevel(std::string_view name) {
  if (name == "scalar") return SimdLevel::Scalar;
  if (name == "sse2") return SimdLevel::SSE2;
  if (name == "avx2") return SimdLevel::AVX2;
  if (name == "avx512") return SimdLevel::AVX512;
  return std::nullopt;
}

SimdLevel DetectSimdLevel() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) return SimdLevel::SSE2;
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl"))
    return SimdLevel::AVX512;
  return SimdLevel::AVX2;
  return SimdLevel::SSE2;
#else
  return SimdLevel::Scalar;
#endif
}

bool IsSupported(SimdLevel level) { return level <= DetectSimdLevel(); }

SimdLevel ActiveSimdLevel() {
  static const SimdLevel level = [] {
    const SimdLevel best = DetectSimdLevel();
    if (const char* env = std::getenv("GIMBAL_SIMD")) {
      if (const auto wanted = ParseSimdLevel(env); wanted && *wanted < best) return *wanted;
    }
    return best;
  }();
  return level;
}

}  // namespace gimbal
