// Run-time CPU dispatch. The default build targets baseline x86-64 (SSE2); wider paths are
// compiled for their own ISA and chosen here at run time.
#pragma once

#include <optional>
#include <string_view>

namespace gimbal {

enum class SimdLevel { Scalar = 0, SSE2 = 1, AVX2 = 2 };

const char* ToString(SimdLevel level);
std::optional<SimdLevel> ParseSimdLevel(std::string_view name);

// The widest level this CPU and this build support (AVX2 also requires FMA).
SimdLevel DetectSimdLevel();
// True when `level` can run here.
bool IsSupported(SimdLevel level);
// The level dispatching uses: DetectSimdLevel(), lowered by the environment variable
// GIMBAL_SIMD=scalar|sse2|avx2 when set (never raised above what the CPU supports).
SimdLevel ActiveSimdLevel();

}  // namespace gimbal
