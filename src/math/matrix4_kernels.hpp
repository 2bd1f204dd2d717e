// Private: the per-ISA general inverses behind matrix4::InverseGeneral.
#pragma once

#include <optional>

#include "gimbal/math/matrix4.hpp"

namespace gimbal::detail {

using InverseFn = std::optional<matrix4>(const matrix4& m, float tolerance);

// The paths behind matrix4::InverseGeneral, which picks SSE2 or AVX2+FMA at run time; the tests
// compare each with the scalar reference (tests/math/inverse_paths_test.cpp).
std::optional<matrix4> InverseGeneralScalar(const matrix4& m, float tolerance);
std::optional<matrix4> InverseGeneralSse2(const matrix4& m, float tolerance);
// Requires IsSupported(SimdLevel::AVX2); falls back to the SSE2 path elsewhere.
std::optional<matrix4> InverseGeneralAvx2(const matrix4& m, float tolerance);

#if defined(__x86_64__)
extern InverseFn* const kInverseGeneralAvx2;
#endif

}  // namespace gimbal::detail
