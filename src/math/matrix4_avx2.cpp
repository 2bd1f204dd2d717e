// AVX2 + FMA general inverse: the SSE2 blockwise algorithm of matrix4.cpp with two 2x2 blocks
// per 256-bit register, (A | D), (B | C) and so on, which halves the block arithmetic. Compiled
// for the baseline ISA with only GIMBAL_AVX2 functions using the wider instructions (see
// batch_avx2.cpp for why).
#include <immintrin.h>

#include <limits>
#include <optional>

#include "gimbal/core/cpu.hpp"
#include "gimbal/math/matrix4.hpp"
#include "matrix4_kernels.hpp"

#if defined(__x86_64__)

#define GIMBAL_AVX2 __attribute__((target("avx2,fma")))

namespace gimbal::detail {
namespace {

// Per 128-bit lane, 2x2 matrices as (m00, m01, m10, m11).
GIMBAL_AVX2 inline __m256 Mul2(__m256 a, __m256 b) {
  return _mm256_fmadd_ps(_mm256_shuffle_ps(a, a, _MM_SHUFFLE(2, 2, 0, 0)),
                         _mm256_shuffle_ps(b, b, _MM_SHUFFLE(1, 0, 1, 0)),
                         _mm256_mul_ps(_mm256_shuffle_ps(a, a, _MM_SHUFFLE(3, 3, 1, 1)),
                                       _mm256_shuffle_ps(b, b, _MM_SHUFFLE(3, 2, 3, 2))));
}
// adj(a) * b
GIMBAL_AVX2 inline __m256 AdjMul2(__m256 a, __m256 b) {
  return _mm256_fmsub_ps(_mm256_shuffle_ps(a, a, _MM_SHUFFLE(0, 0, 3, 3)), b,
                         _mm256_mul_ps(_mm256_shuffle_ps(a, a, _MM_SHUFFLE(2, 2, 1, 1)),
                                       _mm256_shuffle_ps(b, b, _MM_SHUFFLE(1, 0, 3, 2))));
}
// a * adj(b)
GIMBAL_AVX2 inline __m256 MulAdj2(__m256 a, __m256 b) {
  return _mm256_fmsub_ps(a, _mm256_shuffle_ps(b, b, _MM_SHUFFLE(0, 3, 0, 3)),
                         _mm256_mul_ps(_mm256_shuffle_ps(a, a, _MM_SHUFFLE(2, 3, 0, 1)),
                                       _mm256_shuffle_ps(b, b, _MM_SHUFFLE(1, 2, 1, 2))));
}
// Each lane's 2x2 determinant, broadcast across that lane.
GIMBAL_AVX2 inline __m256 Det2(__m256 v) {
  const __m256 t =
      _mm256_mul_ps(v, _mm256_shuffle_ps(v, v, _MM_SHUFFLE(0, 1, 2, 3)));  // ad bc cb da
  const __m256 d = _mm256_sub_ps(t, _mm256_shuffle_ps(t, t, _MM_SHUFFLE(1, 1, 1, 1)));
  return _mm256_shuffle_ps(d, d, _MM_SHUFFLE(0, 0, 0, 0));
}
GIMBAL_AVX2 inline __m256 SwapHalves(__m256 v) { return _mm256_permute2f128_ps(v, v, 0x01); }

GIMBAL_AVX2 std::optional<matrix4> InverseGeneralAvx2Impl(const matrix4& m, float tolerance) {
  const __m256 r02 =
      _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(&m._11)), _mm_load_ps(&m._31), 1);
  const __m256 r13 =
      _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(&m._21)), _mm_load_ps(&m._41), 1);
  const __m256 AC = _mm256_shuffle_ps(r02, r13, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 BD = _mm256_shuffle_ps(r02, r13, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 AD = _mm256_blend_ps(AC, BD, 0xF0);
  const __m256 BC = _mm256_blend_ps(BD, AC, 0xF0);
  const __m256 DA = SwapHalves(AD), CB = SwapHalves(BC);

  const __m256 detAD = Det2(AD), detBC = Det2(BC), detDA = SwapHalves(detAD);
  const __m256 PQ = AdjMul2(AD, BC);  // (A# B | D# C)
  const __m256 XW = _mm256_fmsub_ps(detDA, AD, Mul2(BC, SwapHalves(PQ)));
  const __m256 YZ = _mm256_fmsub_ps(detBC, CB, MulAdj2(DA, PQ));

  // |M| = |A||D| + |B||C| - tr(PQ), in every lane (tr(QP) = tr(PQ) fills the upper half).
  const __m256 t =
      _mm256_mul_ps(PQ, _mm256_shuffle_ps(SwapHalves(PQ), SwapHalves(PQ), _MM_SHUFFLE(3, 1, 2, 0)));
  const __m256 t2 = _mm256_add_ps(t, _mm256_shuffle_ps(t, t, _MM_SHUFFLE(1, 0, 3, 2)));
  const __m256 trace = _mm256_add_ps(t2, _mm256_shuffle_ps(t2, t2, _MM_SHUFFLE(2, 3, 0, 1)));
  // The halves sum the trace in different orders: use the low half's value everywhere so that
  // all four output rows are divided by the same determinant.
  const __m256 detHalves =
      _mm256_sub_ps(_mm256_fmadd_ps(detAD, detDA, _mm256_mul_ps(detBC, SwapHalves(detBC))), trace);
  const __m256 det = _mm256_permute2f128_ps(detHalves, detHalves, 0x00);

  // Hadamard's bound from the blocks: AD*AD + BC*BC holds rows 0, 1 (low) and 3, 2 (high).
  const __m256 u = _mm256_fmadd_ps(AD, AD, _mm256_mul_ps(BC, BC));
  const __m256 w = _mm256_add_ps(u, _mm256_shuffle_ps(u, u, _MM_SHUFFLE(2, 3, 0, 1)));
  const __m256 pr = _mm256_mul_ps(w, _mm256_shuffle_ps(w, w, _MM_SHUFFLE(1, 0, 3, 2)));
  const __m256 rows = _mm256_mul_ps(pr, SwapHalves(pr));
  const __m256 det2 = _mm256_mul_ps(det, det);
  const __m256 ok = _mm256_and_ps(
      _mm256_cmp_ps(det2, _mm256_mul_ps(_mm256_set1_ps(tolerance * tolerance), rows), _CMP_GT_OQ),
      _mm256_cmp_ps(det2, _mm256_set1_ps(std::numeric_limits<float>::min()), _CMP_GE_OQ));
  if ((_mm256_movemask_ps(ok) & 1) == 0) return InverseGeneralScalar(m, tolerance);

  const __m256 even = _mm256_div_ps(_mm256_setr_ps(1, -1, 1, -1, 1, -1, 1, -1), det);
  const __m256 odd = _mm256_xor_ps(even, _mm256_set1_ps(-0.0f));
  const __m256 XZ = _mm256_blend_ps(XW, YZ, 0xF0), YW = _mm256_blend_ps(YZ, XW, 0xF0);
  const __m256 o02 = _mm256_mul_ps(_mm256_shuffle_ps(XZ, YW, _MM_SHUFFLE(1, 3, 1, 3)), even);
  const __m256 o13 = _mm256_mul_ps(_mm256_shuffle_ps(XZ, YW, _MM_SHUFFLE(0, 2, 0, 2)), odd);
  const __m256 probe = _mm256_add_ps(_mm256_mul_ps(o02, _mm256_setzero_ps()),
                                     _mm256_mul_ps(o13, _mm256_setzero_ps()));
  if (_mm256_movemask_ps(_mm256_cmp_ps(probe, probe, _CMP_UNORD_Q)) != 0)
    return InverseGeneralScalar(m, tolerance);
  matrix4 r;
  _mm_store_ps(&r._11, _mm256_castps256_ps128(o02));
  _mm_store_ps(&r._21, _mm256_castps256_ps128(o13));
  _mm_store_ps(&r._31, _mm256_extractf128_ps(o02, 1));
  _mm_store_ps(&r._41, _mm256_extractf128_ps(o13, 1));
  return r;
}

}  // namespace

InverseFn* const kInverseGeneralAvx2 = InverseGeneralAvx2Impl;

std::optional<matrix4> InverseGeneralAvx2(const matrix4& m, float tolerance) {
  if (!IsSupported(SimdLevel::AVX2)) return InverseGeneralSse2(m, tolerance);
  return InverseGeneralAvx2Impl(m, tolerance);
}

}  // namespace gimbal::detail

#endif
