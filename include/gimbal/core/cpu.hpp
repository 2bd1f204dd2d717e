// Run-time CPU dispatch. The default build targets baseline x86-64 (SSE2); wider paths are
// compiled for their own ISA and chosen here at run time.
#pragma once

#include <optional>
#include <string_view>

namespace gimbal {

enum class SimdLevel { Scalar = 0, SSE2 = 1, AVX2 = 2, AVX512 = 3 };

const char* ToString(SimdLevel level);
std::optional<SimdLevel> ParseSimdLevel(std::string_view name);

// The widest level this CPU and this build support (AVX2 also requires FMA; AVX512 means F and
// VL, with AVX2 and FMA). Paths without an AVX-512 kernel use their AVX2 one at that level.
SimdLevel DetectSimdLevel();
// True when `level` can run here.
bool IsSupported(SimdLevel level);
// The level dispatching uses: DetectSimdLevel(), lowered by the environment variable
// GIMBAL_SIMD=scalar|sse2|avx2|avx512 when set (never raised above what the CPU supports).
SimdLevel ActiveSimdLevel();

}  // namespace gimbal
