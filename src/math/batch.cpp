// Batch transforms: the scalar reference, the SSE2 path (x86-64 baseline) and the dispatch.
#include "gimbal/math/batch.hpp"

#include <cstdint>
#include <limits>

#include "batch_kernels.hpp"
#include "gimbal/core/check.hpp"

#if defined(__x86_64__)
#include <emmintrin.h>
#endif

namespace gimbal {
namespace detail {
namespace {

void ScalarPoints(const point3* in, point3* out, size_t n, const matrix4& m) {
  for (size_t i = 0; i < n; ++i) out[i] = in[i] * m;
}

void ScalarPointsH(const point3* in, point4* out, size_t n, const matrix4& m) {
  for (size_t i = 0; i < n; ++i) out[i] = point4(in[i], 1.0f) * m;
}

void ScalarNormals(const point3* in, point3* out, size_t n, const matrix4& m) {
  const normalMatrix nm = normalMatrix::AsIs(m);
  for (size_t i = 0; i < n; ++i) out[i] = TransformNormal(in[i], nm);
}

}  // namespace

const BatchKernels kScalarBatch{ScalarPoints, ScalarPointsH, ScalarNormals};

#if defined(__x86_64__)
namespace {

// Four packed points (x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3) to x, y, z lanes and back.
inline void Deinterleave(__m128 a, __m128 b, __m128 c, __m128& x, __m128& y, __m128& z) {
  const __m128 t = _mm_shuffle_ps(b, c, _MM_SHUFFLE(1, 0, 3, 2));
  x = _mm_shuffle_ps(a, t, _MM_SHUFFLE(3, 0, 3, 0));
  y = _mm_shuffle_ps(_mm_shuffle_ps(a, b, _MM_SHUFFLE(0, 0, 1, 1)),
                     _mm_shuffle_ps(b, c, _MM_SHUFFLE(2, 2, 3, 3)), _MM_SHUFFLE(2, 0, 2, 0));
  z = _mm_shuffle_ps(_mm_shuffle_ps(a, b, _MM_SHUFFLE(1, 1, 2, 2)),
                     _mm_shuffle_ps(c, c, _MM_SHUFFLE(3, 3, 0, 0)), _MM_SHUFFLE(2, 0, 2, 0));
}

inline void Interleave(__m128 x, __m128 y, __m128 z, __m128& a, __m128& b, __m128& c) {
  a = _mm_shuffle_ps(_mm_shuffle_ps(x, y, _MM_SHUFFLE(0, 0, 0, 0)),
                     _mm_shuffle_ps(z, x, _MM_SHUFFLE(1, 1, 0, 0)), _MM_SHUFFLE(2, 0, 2, 0));
  b = _mm_shuffle_ps(_mm_shuffle_ps(y, z, _MM_SHUFFLE(1, 1, 1, 1)),
                     _mm_shuffle_ps(x, y, _MM_SHUFFLE(2, 2, 2, 2)), _MM_SHUFFLE(2, 0, 2, 0));
  c = _mm_shuffle_ps(_mm_shuffle_ps(z, x, _MM_SHUFFLE(3, 3, 2, 2)),
                     _mm_shuffle_ps(y, z, _MM_SHUFFLE(3, 3, 3, 3)), _MM_SHUFFLE(2, 0, 2, 0));
}

// ((x * c0 + y * c1) + z * c2): the scalar reference's order, so SSE2 results are
// bit-identical to it.
inline __m128 Dot3(__m128 x, __m128 y, __m128 z, __m128 c0, __m128 c1, __m128 c2) {
  return _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, c0), _mm_mul_ps(y, c1)), _mm_mul_ps(z, c2));
}

template <bool kNormalize>
void Sse2Packed(const point3* in, point3* out, size_t n, const matrix4& mat) {
  const bool stream = n * sizeof(point3) >= kStreamingStoreBytes;
  size_t i = 0;
  const normalMatrix nm = normalMatrix::AsIs(mat);
  auto scalar = [&](size_t k) { out[k] = kNormalize ? TransformNormal(in[k], nm) : in[k] * mat; };
  if (stream)
    for (; i < n && reinterpret_cast<uintptr_t>(out + i) % 16 != 0; ++i) scalar(i);

  const __m128 m11 = _mm_set1_ps(mat._11), m12 = _mm_set1_ps(mat._12), m13 = _mm_set1_ps(mat._13);
  const __m128 m21 = _mm_set1_ps(mat._21), m22 = _mm_set1_ps(mat._22), m23 = _mm_set1_ps(mat._23);
  const __m128 m31 = _mm_set1_ps(mat._31), m32 = _mm_set1_ps(mat._32), m33 = _mm_set1_ps(mat._33);
  const __m128 m41 = _mm_set1_ps(mat._41), m42 = _mm_set1_ps(mat._42), m43 = _mm_set1_ps(mat._43);
  const __m128 one = _mm_set1_ps(1.0f);
  const __m128 lo = _mm_set1_ps(std::numeric_limits<float>::min());
  const __m128 hi = _mm_set1_ps(std::numeric_limits<float>::max());

  for (; i + 4 <= n; i += 4) {
    const float* src = &in[i].x;
    __m128 x, y, z;
    Deinterleave(_mm_loadu_ps(src), _mm_loadu_ps(src + 4), _mm_loadu_ps(src + 8), x, y, z);
    __m128 X = Dot3(x, y, z, m11, m21, m31);
    __m128 Y = Dot3(x, y, z, m12, m22, m32);
    __m128 Z = Dot3(x, y, z, m13, m23, m33);
    if constexpr (kNormalize) {
      const __m128 len2 =
          _mm_add_ps(_mm_add_ps(_mm_mul_ps(X, X), _mm_mul_ps(Y, Y)), _mm_mul_ps(Z, Z));
      // Zero, tiny, huge or NaN lengths: the scalar reference rescales or keeps them.
      const __m128 inRange = _mm_and_ps(_mm_cmpge_ps(len2, lo), _mm_cmple_ps(len2, hi));
      if (_mm_movemask_ps(inRange) != 0xF) {
        for (size_t k = i; k < i + 4; ++k) scalar(k);
        continue;
      }
      const __m128 inv = _mm_div_ps(one, _mm_sqrt_ps(len2));
      X = _mm_mul_ps(X, inv);
      Y = _mm_mul_ps(Y, inv);
      Z = _mm_mul_ps(Z, inv);
    } else {
      X = _mm_add_ps(X, m41);
      Y = _mm_add_ps(Y, m42);
      Z = _mm_add_ps(Z, m43);
    }
    __m128 a, b, c;
    Interleave(X, Y, Z, a, b, c);
    float* dst = &out[i].x;
    if (stream) {
      _mm_stream_ps(dst, a);
      _mm_stream_ps(dst + 4, b);
      _mm_stream_ps(dst + 8, c);
    } else {
      _mm_storeu_ps(dst, a);
      _mm_storeu_ps(dst + 4, b);
      _mm_storeu_ps(dst + 8, c);
    }
  }
  if (stream) _mm_sfence();
  for (; i < n; ++i) scalar(i);
}

void Sse2Points(const point3* in, point3* out, size_t n, const matrix4& m) {
  Sse2Packed<false>(in, out, n, m);
}

void Sse2Normals(const point3* in, point3* out, size_t n, const matrix4& m) {
  Sse2Packed<true>(in, out, n, m);
}

void Sse2PointsH(const point3* in, point4* out, size_t n, const matrix4& m) {
  const bool stream =
      n * sizeof(point4) >= kStreamingStoreBytes && reinterpret_cast<uintptr_t>(out) % 16 == 0;
  const __m128 r0 = _mm_loadu_ps(&m._11), r1 = _mm_loadu_ps(&m._21);
  const __m128 r2 = _mm_loadu_ps(&m._31), r3 = _mm_loadu_ps(&m._41);
  for (size_t i = 0; i < n; ++i) {
    const __m128 v = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(in[i].x), r0),
                                                      _mm_mul_ps(_mm_set1_ps(in[i].y), r1)),
                                           _mm_mul_ps(_mm_set1_ps(in[i].z), r2)),
                                r3);
    if (stream) {
      _mm_stream_ps(&out[i].x, v);
    } else {
      _mm_storeu_ps(&out[i].x, v);
    }
  }
  if (stream) _mm_sfence();
}

}  // namespace

const BatchKernels kSse2Batch{Sse2Points, Sse2PointsH, Sse2Normals};
#endif

}  // namespace detail

namespace {

const detail::BatchKernels& Kernels(SimdLevel level) {
  GIMBAL_CHECK(IsSupported(level));
#if defined(__x86_64__)
  switch (level) {
    case SimdLevel::AVX512:
      return detail::kAvx512Batch;
    case SimdLevel::AVX2:
      return detail::kAvx2Batch;
    case SimdLevel::SSE2:
      return detail::kSse2Batch;
    case SimdLevel::Scalar:
      break;
  }
#endif
  return detail::kScalarBatch;
}

}  // namespace

void TransformPoints(SimdLevel level, std::span<const point3> in, std::span<point3> out,
                     const matrix4& m) {
  GIMBAL_CHECK(in.size() == out.size());
  Kernels(level).points(in.data(), out.data(), in.size(), m);
}

void TransformPoints(SimdLevel level, std::span<const point3> in, std::span<point4> out,
                     const matrix4& m) {
  GIMBAL_CHECK(in.size() == out.size());
  Kernels(level).pointsH(in.data(), out.data(), in.size(), m);
}

void TransformNormals(SimdLevel level, std::span<const point3> in, std::span<point3> out,
                      const normalMatrix& nm) {
  GIMBAL_CHECK(in.size() == out.size());
  Kernels(level).normals(in.data(), out.data(), in.size(), nm.Matrix());
}

void TransformPoints(std::span<const point3> in, std::span<point3> out, const matrix4& m) {
  TransformPoints(ActiveSimdLevel(), in, out, m);
}

void TransformPoints(std::span<const point3> in, std::span<point4> out, const matrix4& m) {
  TransformPoints(ActiveSimdLevel(), in, out, m);
}

void TransformNormals(std::span<const point3> in, std::span<point3> out, const normalMatrix& nm) {
  TransformNormals(ActiveSimdLevel(), in, out, nm);
}

}  // namespace gimbal
