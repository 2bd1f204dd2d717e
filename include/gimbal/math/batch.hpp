// Batch transforms over arrays: the vertex stage of the pipeline. The scalar loop is the
// reference; SSE2 and AVX2+FMA paths are chosen at run time (ActiveSimdLevel()) and tested
// against it. SSE2 results are bit-identical to the reference; AVX2 ones agree within a few
// float ulps (fused multiply-adds, and rsqrt with a Newton step for normals). Large outputs (8 MiB
// and up) are written with streaming stores, so a transform costs about as much as copying the same
// bytes.
//
// `in` and `out` must have the same length; they may be the same array but must not otherwise
// overlap.
#pragma once

#include <cstddef>
#include <span>

#include "gimbal/core/cpu.hpp"
#include "gimbal/math/matrix4.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/math/point4.hpp"

namespace gimbal {

// Output size from which stores bypass the cache.
inline constexpr size_t kStreamingStoreBytes = size_t{8} << 20;

// out[i] = in[i] * m with w = 1 and no divide (affine m).
void TransformPoints(std::span<const point3> in, std::span<point3> out, const matrix4& m);
// out[i] = (in[i], 1) * m: homogeneous results, e.g. clip space for world * view * projection.
void TransformPoints(std::span<const point3> in, std::span<point4> out, const matrix4& m);
// out[i] = TransformNormal(in[i], nm). Zero-length results stay zero.
void TransformNormals(std::span<const point3> in, std::span<point3> out, const normalMatrix& nm);

// The same operations on an explicit path, for tests and benchmarks. `level` must be
// supported by this CPU (IsSupported).
void TransformPoints(SimdLevel level, std::span<const point3> in, std::span<point3> out,
                     const matrix4& m);
void TransformPoints(SimdLevel level, std::span<const point3> in, std::span<point4> out,
                     const matrix4& m);
void TransformNormals(SimdLevel level, std::span<const point3> in, std::span<point3> out,
                      const normalMatrix& nm);

}  // namespace gimbal
