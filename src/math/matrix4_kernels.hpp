// Private: the per-ISA general inverses behind matrix4::InverseGeneral.
#pragma once

#include <optional>

#include "gimbal/math/matrix4.hpp"

namespace gimbal::detail {

using InverseFn = std::optional<matrix4>(const matrix4& m, float tolerance);

#if defined(__x86_64__)
extern InverseFn* const kInverseGeneralAvx2;
#endif

}  // namespace gimbal::detail
