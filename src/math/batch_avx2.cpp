// AVX2 + FMA batch kernels. This file is compiled for the baseline ISA: only the functions
// marked GIMBAL_AVX2 use the wider instructions, so no inline function from a shared header
// can be emitted with them and picked by the linker for callers on older CPUs.
#include <immintrin.h>

#include <cstdint>
#include <limits>

#include "batch_kernels.hpp"
#include "gimbal/math/batch.hpp"

#if defined(__x86_64__)

#define GIMBAL_AVX2 __attribute__((target("avx2,fma")))

namespace gimbal::detail {
namespace {

// Eight packed points, one group of four per 128-bit lane, to x, y, z and back; the
// shuffles are the per-lane SSE2 ones.
GIMBAL_AVX2 inline void Deinterleave8(__m256 a, __m256 b, __m256 c, __m256& x, __m256& y,
                                      __m256& z) {
  const __m256 t = _mm256_shuffle_ps(b, c, _MM_SHUFFLE(1, 0, 3, 2));
  x = _mm256_shuffle_ps(a, t, _MM_SHUFFLE(3, 0, 3, 0));
  y = _mm256_shuffle_ps(_mm256_shuffle_ps(a, b, _MM_SHUFFLE(0, 0, 1, 1)),
                        _mm256_shuffle_ps(b, c, _MM_SHUFFLE(2, 2, 3, 3)), _MM_SHUFFLE(2, 0, 2, 0));
  z = _mm256_shuffle_ps(_mm256_shuffle_ps(a, b, _MM_SHUFFLE(1, 1, 2, 2)),
                        _mm256_shuffle_ps(c, c, _MM_SHUFFLE(3, 3, 0, 0)), _MM_SHUFFLE(2, 0, 2, 0));
}

GIMBAL_AVX2 inline void Interleave8(__m256 x, __m256 y, __m256 z, __m256& a, __m256& b, __m256& c) {
  a = _mm256_shuffle_ps(_mm256_shuffle_ps(x, y, _MM_SHUFFLE(0, 0, 0, 0)),
                        _mm256_shuffle_ps(z, x, _MM_SHUFFLE(1, 1, 0, 0)), _MM_SHUFFLE(2, 0, 2, 0));
  b = _mm256_shuffle_ps(_mm256_shuffle_ps(y, z, _MM_SHUFFLE(1, 1, 1, 1)),
                        _mm256_shuffle_ps(x, y, _MM_SHUFFLE(2, 2, 2, 2)), _MM_SHUFFLE(2, 0, 2, 0));
  c = _mm256_shuffle_ps(_mm256_shuffle_ps(z, x, _MM_SHUFFLE(3, 3, 2, 2)),
                        _mm256_shuffle_ps(y, z, _MM_SHUFFLE(3, 3, 3, 3)), _MM_SHUFFLE(2, 0, 2, 0));
}

GIMBAL_AVX2 inline __m256 Load2x128(const float* lo, const float* hi) {
  return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(lo)), _mm_loadu_ps(hi), 1);
}

template <bool kNormalize>
GIMBAL_AVX2 void Avx2Packed(const point3* in, point3* out, size_t n, const matrix4& mat) {
  const bool stream = n * sizeof(point3) >= kStreamingStoreBytes;
  const normalMatrix nm = normalMatrix::AsIs(mat);
  size_t i = 0;
  if (stream)
    for (; i < n && reinterpret_cast<uintptr_t>(out + i) % 32 != 0; ++i)
      out[i] = kNormalize ? TransformNormal(in[i], nm) : in[i] * mat;

  const __m256 m11 = _mm256_set1_ps(mat._11), m12 = _mm256_set1_ps(mat._12),
               m13 = _mm256_set1_ps(mat._13);
  const __m256 m21 = _mm256_set1_ps(mat._21), m22 = _mm256_set1_ps(mat._22),
               m23 = _mm256_set1_ps(mat._23);
  const __m256 m31 = _mm256_set1_ps(mat._31), m32 = _mm256_set1_ps(mat._32),
               m33 = _mm256_set1_ps(mat._33);
  const __m256 m41 = _mm256_set1_ps(mat._41), m42 = _mm256_set1_ps(mat._42),
               m43 = _mm256_set1_ps(mat._43);
  const __m256 half = _mm256_set1_ps(0.5f), threeHalves = _mm256_set1_ps(1.5f);
  const __m256 lo = _mm256_set1_ps(std::numeric_limits<float>::min());
  const __m256 hi = _mm256_set1_ps(std::numeric_limits<float>::max());

  for (; i + 8 <= n; i += 8) {
    const float* s = &in[i].x;
    __m256 x, y, z;
    Deinterleave8(Load2x128(s, s + 12), Load2x128(s + 4, s + 16), Load2x128(s + 8, s + 20), x, y,
                  z);
    __m256 X, Y, Z;
    if constexpr (kNormalize) {
      X = _mm256_fmadd_ps(z, m31, _mm256_fmadd_ps(y, m21, _mm256_mul_ps(x, m11)));
      Y = _mm256_fmadd_ps(z, m32, _mm256_fmadd_ps(y, m22, _mm256_mul_ps(x, m12)));
      Z = _mm256_fmadd_ps(z, m33, _mm256_fmadd_ps(y, m23, _mm256_mul_ps(x, m13)));
      const __m256 len2 = _mm256_fmadd_ps(Z, Z, _mm256_fmadd_ps(Y, Y, _mm256_mul_ps(X, X)));
      // Zero, tiny, huge or NaN lengths: the scalar reference rescales or keeps them.
      const __m256 inRange =
          _mm256_and_ps(_mm256_cmp_ps(len2, lo, _CMP_GE_OQ), _mm256_cmp_ps(len2, hi, _CMP_LE_OQ));
      if (_mm256_movemask_ps(inRange) != 0xFF) {
        for (size_t k = i; k < i + 8; ++k) out[k] = TransformNormal(in[k], nm);
        continue;
      }
      // rsqrt plus one Newton step (~23 bits) instead of sqrt and divide: this path is
      // memory-bound only if the arithmetic stays cheap.
      const __m256 y0 = _mm256_rsqrt_ps(len2);
      const __m256 halfXy0 = _mm256_mul_ps(_mm256_mul_ps(half, len2), y0);
      const __m256 inv = _mm256_mul_ps(y0, _mm256_fnmadd_ps(halfXy0, y0, threeHalves));
      X = _mm256_mul_ps(X, inv);
      Y = _mm256_mul_ps(Y, inv);
      Z = _mm256_mul_ps(Z, inv);
    } else {
      X = _mm256_fmadd_ps(z, m31, _mm256_fmadd_ps(y, m21, _mm256_fmadd_ps(x, m11, m41)));
      Y = _mm256_fmadd_ps(z, m32, _mm256_fmadd_ps(y, m22, _mm256_fmadd_ps(x, m12, m42)));
      Z = _mm256_fmadd_ps(z, m33, _mm256_fmadd_ps(y, m23, _mm256_fmadd_ps(x, m13, m43)));
    }
    __m256 a, b, c;
    Interleave8(X, Y, Z, a, b, c);
    // Lane 0 holds points 0-3, lane 1 points 4-7: regroup into three contiguous 32-byte runs.
    const __m256 o0 = _mm256_permute2f128_ps(a, b, 0x20);
    const __m256 o1 = _mm256_permute2f128_ps(c, a, 0x30);
    const __m256 o2 = _mm256_permute2f128_ps(b, c, 0x31);
    float* d = &out[i].x;
    if (stream) {
      _mm256_stream_ps(d, o0);
      _mm256_stream_ps(d + 8, o1);
      _mm256_stream_ps(d + 16, o2);
    } else {
      _mm256_storeu_ps(d, o0);
      _mm256_storeu_ps(d + 8, o1);
      _mm256_storeu_ps(d + 16, o2);
    }
  }
  if (stream) _mm_sfence();
  for (; i < n; ++i) out[i] = kNormalize ? TransformNormal(in[i], nm) : in[i] * mat;
}

GIMBAL_AVX2 void Avx2Points(const point3* in, point3* out, size_t n, const matrix4& m) {
  Avx2Packed<false>(in, out, n, m);
}

GIMBAL_AVX2 void Avx2Normals(const point3* in, point3* out, size_t n, const matrix4& m) {
  Avx2Packed<true>(in, out, n, m);
}

// Two points per register: one in each 128-bit lane.
GIMBAL_AVX2 void Avx2PointsH(const point3* in, point4* out, size_t n, const matrix4& m) {
  const bool stream = n * sizeof(point4) >= kStreamingStoreBytes;
  size_t i = 0;
  if (stream)
    for (; i < n && reinterpret_cast<uintptr_t>(out + i) % 32 != 0; ++i)
      out[i] = point4(in[i], 1.0f) * m;
  const __m256 r0 = _mm256_broadcast_ps(reinterpret_cast<const __m128*>(&m._11));
  const __m256 r1 = _mm256_broadcast_ps(reinterpret_cast<const __m128*>(&m._21));
  const __m256 r2 = _mm256_broadcast_ps(reinterpret_cast<const __m128*>(&m._31));
  const __m256 r3 = _mm256_broadcast_ps(reinterpret_cast<const __m128*>(&m._41));
  for (; i + 2 <= n; i += 2) {
    const __m256 x = _mm256_setr_m128(_mm_set1_ps(in[i].x), _mm_set1_ps(in[i + 1].x));
    const __m256 y = _mm256_setr_m128(_mm_set1_ps(in[i].y), _mm_set1_ps(in[i + 1].y));
    const __m256 z = _mm256_setr_m128(_mm_set1_ps(in[i].z), _mm_set1_ps(in[i + 1].z));
    const __m256 v = _mm256_fmadd_ps(z, r2, _mm256_fmadd_ps(y, r1, _mm256_fmadd_ps(x, r0, r3)));
    if (stream) {
      _mm256_stream_ps(&out[i].x, v);
    } else {
      _mm256_storeu_ps(&out[i].x, v);
    }
  }
  if (stream) _mm_sfence();
  for (; i < n; ++i) out[i] = point4(in[i], 1.0f) * m;
}

}  // namespace

const BatchKernels kAvx2Batch{Avx2Points, Avx2PointsH, Avx2Normals};

}  // namespace gimbal::detail

#endif
