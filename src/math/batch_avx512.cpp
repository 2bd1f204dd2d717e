// AVX-512 (F + VL) batch kernel for normals: sixteen per iteration. Like batch_avx2.cpp, the file
// is compiled for the baseline ISA and only the functions marked GIMBAL_AVX512 use the wider
// instructions, so no shared inline function is emitted with them.
#include <immintrin.h>

#include <array>
#include <cstdint>
#include <limits>

#include "batch_kernels.hpp"
#include "gimbal/math/batch.hpp"

#if defined(__x86_64__)

#define GIMBAL_AVX512 __attribute__((target("avx512f,avx512vl,fma")))

namespace gimbal::detail {
namespace {

// Permutation tables for 16 packed (x, y, z) points in three registers (floats 0-15, 16-31,
// 32-47). Deinterleaving takes component c of point i (float 3i + c) in two two-source
// permutes: first from the first two registers, then the rest from the third.
struct Tables {
  std::array<std::array<int32_t, 16>, 3> gather1{}, gather2{};    // per component
  std::array<std::array<int32_t, 16>, 3> scatter1{}, scatter2{};  // per output register
};

constexpr Tables MakeTables() {
  Tables t;
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < 16; ++i) {
      const int f = 3 * i + c;
      t.gather1[size_t(c)][size_t(i)] = f < 32 ? f : 0;
      t.gather2[size_t(c)][size_t(i)] = f < 32 ? i : 16 + (f - 32);
    }
  }
  // Output register r holds floats 16r .. 16r + 15; float k is component k % 3 of point k / 3.
  // First x and y (x: indices 0-15, y: 16-31), then z from the second source.
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < 16; ++j) {
      const int k = 16 * r + j, point = k / 3, c = k % 3;
      t.scatter1[size_t(r)][size_t(j)] = c == 0 ? point : (c == 1 ? 16 + point : 0);
      t.scatter2[size_t(r)][size_t(j)] = c == 2 ? 16 + point : j;
    }
  }
  return t;
}

constexpr Tables kTables = MakeTables();

GIMBAL_AVX512 inline __m512i Index(const std::array<int32_t, 16>& a) {
  return _mm512_loadu_si512(a.data());
}

GIMBAL_AVX512 void Avx512Normals(const point3* in, point3* out, size_t n, const matrix4& mat) {
  const bool stream = n * sizeof(point3) >= kStreamingStoreBytes;
  const normalMatrix nm = normalMatrix::AsIs(mat);
  size_t i = 0;
  if (stream)
    for (; i < n && reinterpret_cast<uintptr_t>(out + i) % 64 != 0; ++i)
      out[i] = TransformNormal(in[i], nm);

  __m512i g1[3], g2[3], s1[3], s2[3];
  for (int k = 0; k < 3; ++k) {
    g1[k] = Index(kTables.gather1[size_t(k)]);
    g2[k] = Index(kTables.gather2[size_t(k)]);
    s1[k] = Index(kTables.scatter1[size_t(k)]);
    s2[k] = Index(kTables.scatter2[size_t(k)]);
  }
  const __m512 m11 = _mm512_set1_ps(mat._11), m12 = _mm512_set1_ps(mat._12),
               m13 = _mm512_set1_ps(mat._13);
  const __m512 m21 = _mm512_set1_ps(mat._21), m22 = _mm512_set1_ps(mat._22),
               m23 = _mm512_set1_ps(mat._23);
  const __m512 m31 = _mm512_set1_ps(mat._31), m32 = _mm512_set1_ps(mat._32),
               m33 = _mm512_set1_ps(mat._33);
  const __m512 half = _mm512_set1_ps(0.5f), threeHalves = _mm512_set1_ps(1.5f);
  const __m512 lo = _mm512_set1_ps(std::numeric_limits<float>::min());
  const __m512 hi = _mm512_set1_ps(std::numeric_limits<float>::max());

  for (; i + 16 <= n; i += 16) {
    const float* s = &in[i].x;
    const __m512 a = _mm512_loadu_ps(s), b = _mm512_loadu_ps(s + 16), c = _mm512_loadu_ps(s + 32);
    __m512 v[3];
    for (int k = 0; k < 3; ++k)
      v[k] = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, g1[k], b), g2[k], c);
    const __m512 x = v[0], y = v[1], z = v[2];
    __m512 X = _mm512_fmadd_ps(z, m31, _mm512_fmadd_ps(y, m21, _mm512_mul_ps(x, m11)));
    __m512 Y = _mm512_fmadd_ps(z, m32, _mm512_fmadd_ps(y, m22, _mm512_mul_ps(x, m12)));
    __m512 Z = _mm512_fmadd_ps(z, m33, _mm512_fmadd_ps(y, m23, _mm512_mul_ps(x, m13)));
    const __m512 len2 = _mm512_fmadd_ps(Z, Z, _mm512_fmadd_ps(Y, Y, _mm512_mul_ps(X, X)));
    // Zero, tiny, huge or NaN lengths: the scalar reference rescales or keeps them.
    const __mmask16 inRange =
        _mm512_cmp_ps_mask(len2, lo, _CMP_GE_OQ) & _mm512_cmp_ps_mask(len2, hi, _CMP_LE_OQ);
    if (inRange != 0xFFFF) {
      for (size_t k = i; k < i + 16; ++k) out[k] = TransformNormal(in[k], nm);
      continue;
    }
    // rsqrt14 plus one Newton step (~28 bits).
    const __m512 y0 = _mm512_maskz_rsqrt14_ps(0xFFFF, len2);  // (no undefined upper lanes)
    const __m512 halfXy0 = _mm512_mul_ps(_mm512_mul_ps(half, len2), y0);
    const __m512 inv = _mm512_mul_ps(y0, _mm512_fnmadd_ps(halfXy0, y0, threeHalves));
    X = _mm512_mul_ps(X, inv);
    Y = _mm512_mul_ps(Y, inv);
    Z = _mm512_mul_ps(Z, inv);
    float* d = &out[i].x;
    for (int r = 0; r < 3; ++r) {
      const __m512 o = _mm512_permutex2var_ps(_mm512_permutex2var_ps(X, s1[r], Y), s2[r], Z);
      if (stream) {
        _mm512_stream_ps(d + 16 * r, o);
      } else {
        _mm512_storeu_ps(d + 16 * r, o);
      }
    }
  }
  if (stream) _mm_sfence();
  for (; i < n; ++i) out[i] = TransformNormal(in[i], nm);
}

}  // namespace

// Only normals gain from the wider registers (their arithmetic is what keeps the AVX2 kernel
// above the cost of copying the bytes). Measured on an AMD EPYC with AVX-512: points through the
// 512-bit permutes ran at half the speed of the AVX2 kernel, which already keeps up with memory,
// so points and homogeneous points keep the AVX2 kernels at this level.
const BatchKernels kAvx512Batch{kAvx2Batch.points, kAvx2Batch.pointsH, Avx512Normals};

}  // namespace gimbal::detail

#endif
