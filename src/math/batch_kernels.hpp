// Private: the per-ISA kernel tables behind batch.hpp.
#pragma once

#include <cstddef>

#include "gimbal/math/matrix4.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/math/point4.hpp"

namespace gimbal::detail {

struct BatchKernels {
  void (*points)(const point3* in, point3* out, size_t n, const matrix4& m);
  void (*pointsH)(const point3* in, point4* out, size_t n, const matrix4& m);
  // m: the normal matrix's Matrix().
  void (*normals)(const point3* in, point3* out, size_t n, const matrix4& m);
};

extern const BatchKernels kScalarBatch;
#if defined(__x86_64__)
extern const BatchKernels kSse2Batch;
extern const BatchKernels kAvx2Batch;
extern const BatchKernels kAvx512Batch;
#endif

}  // namespace gimbal::detail
