// The AVX2 + FMA general inverse. This file is built for the baseline ISA; only GIMBAL_AVX2
// functions use the wider instructions, so no shared inline function is emitted with them and
// picked by the linker for callers on older CPUs.
#include "gimbal/core/cpu.hpp"
#include "gimbal/math/matrix4.hpp"
#include "matrix4_kernels.hpp"

#if defined(__x86_64__)
#include <immintrin.h>

#include <limits>

#define GIMBAL_AVX2 __attribute__((target("avx2,fma")))

namespace gimbal::detail {
namespace {

// The cofactor kernel of inverse_sse.hpp with rows paired in 256-bit registers: (r0 | r2) and
// (r1 | r3) give all swizzles, minors and cofactor rows in half the arithmetic.
GIMBAL_AVX2 inline __m256 Pair(const float* lo, const float* hi) {
  return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(lo)), _mm_load_ps(hi), 1);
}
GIMBAL_AVX2 inline __m256 SwapHalves(__m256 v) { return _mm256_permute2f128_ps(v, v, 0x01); }

struct Swizzles8 {
  __m256 s1, s2, s3;
};
GIMBAL_AVX2 inline Swizzles8 Swizzle8(__m256 r) {
  return {_mm256_permute_ps(r, _MM_SHUFFLE(0, 0, 0, 1)),
          _mm256_permute_ps(r, _MM_SHUFFLE(1, 1, 2, 2)),
          _mm256_permute_ps(r, _MM_SHUFFLE(2, 3, 3, 3))};
}
GIMBAL_AVX2 inline Swizzles8 SwapHalves(const Swizzles8& w) {
  return {SwapHalves(w.s1), SwapHalves(w.s2), SwapHalves(w.s3)};
}

GIMBAL_AVX2 std::optional<matrix4> InverseGeneralAvx2Impl(const matrix4& m, float tolerance) {
  // Every return names `result`, so it is built in the caller's storage (no copy).
  std::optional<matrix4> result;
  const __m256 r02 = Pair(&m._11, &m._31), r13 = Pair(&m._21, &m._41);
  const Swizzles8 w02 = Swizzle8(r02), w13 = Swizzle8(r13);
  const Swizzles8 w20 = SwapHalves(w02), w31 = SwapHalves(w13);
  // (minors of rows 2, 3 | minors of rows 0, 1), in inverse_sse.hpp's F1, F2, F3 arrangement.
  const __m256 f1 = _mm256_fmsub_ps(w20.s2, w31.s3, _mm256_mul_ps(w20.s3, w31.s2));
  const __m256 f2 = _mm256_fmsub_ps(w20.s1, w31.s3, _mm256_mul_ps(w20.s3, w31.s1));
  const __m256 f3 = _mm256_fmsub_ps(w20.s1, w31.s2, _mm256_mul_ps(w20.s2, w31.s1));
  // (cofactor row 0 | row 2) and (row 1 | row 3), signs still to apply.
  const __m256 c02 =
      _mm256_fmadd_ps(w13.s3, f3, _mm256_fmsub_ps(w13.s1, f1, _mm256_mul_ps(w13.s2, f2)));
  const __m256 c13 =
      _mm256_fmadd_ps(w02.s3, f3, _mm256_fmsub_ps(w02.s1, f1, _mm256_mul_ps(w02.s2, f2)));

  // det = row 0 . its signed cofactors, in every lane of an xmm register.
  const __m128 r0 = _mm256_castps256_ps128(r02);
  const __m128 d = _mm_mul_ps(_mm_xor_ps(r0, _mm_setr_ps(0.0f, -0.0f, 0.0f, -0.0f)),
                              _mm256_castps256_ps128(c02));
  const __m128 dd = _mm_add_ps(d, _mm_shuffle_ps(d, d, _MM_SHUFFLE(1, 0, 3, 2)));
  const __m128 det = _mm_add_ps(dd, _mm_shuffle_ps(dd, dd, _MM_SHUFFLE(2, 3, 0, 1)));

  // The AM-GM form of Hadamard's bound, as in inverse_sse.hpp; the rest goes to the reference.
  const __m256 sq = _mm256_fmadd_ps(r13, r13, _mm256_mul_ps(r02, r02));
  const __m128 s4 = _mm_add_ps(_mm256_castps256_ps128(sq), _mm256_extractf128_ps(sq, 1));
  const __m128 s2 = _mm_add_ps(s4, _mm_movehl_ps(s4, s4));
  const __m128 quarter = _mm_mul_ss(_mm_add_ss(s2, _mm_shuffle_ps(s2, s2, 1)), _mm_set_ss(0.25f));
  const __m128 quarter2 = _mm_mul_ss(quarter, quarter);
  const __m128 det2 = _mm_mul_ss(det, det);
  const __m128 clearly = _mm_and_ps(
      _mm_cmpgt_ss(det2,
                   _mm_mul_ss(_mm_set_ss(tolerance * tolerance), _mm_mul_ss(quarter2, quarter2))),
      _mm_cmpge_ss(det2, _mm_set_ss(std::numeric_limits<float>::min())));
  if ((_mm_movemask_ps(clearly) & 1) == 0) {
    result = InverseGeneralSse2(m, tolerance);
    return result;
  }

  // Transpose (c0, c1, c2, c3) and scale: rows (0 | 2) by (+ - + -) / det, (1 | 3) by (- + - +).
  const __m256 lo = _mm256_unpacklo_ps(c02, c13), hi = _mm256_unpackhi_ps(c02, c13);
  const __m256 a = _mm256_permute2f128_ps(lo, hi, 0x20), b = _mm256_permute2f128_ps(lo, hi, 0x31);
  const __m128 even4 = _mm_div_ps(_mm_setr_ps(1.0f, -1.0f, 1.0f, -1.0f), det);
  const __m256 even = _mm256_set_m128(even4, even4);
  const __m256 odd = _mm256_xor_ps(even, _mm256_set1_ps(-0.0f));
  const __m256 o02 = _mm256_mul_ps(_mm256_shuffle_ps(a, b, _MM_SHUFFLE(1, 0, 1, 0)), even);
  const __m256 o13 = _mm256_mul_ps(_mm256_shuffle_ps(a, b, _MM_SHUFFLE(3, 2, 3, 2)), odd);
  matrix4& r = result.emplace(matrix4::NoInit{});
  _mm_store_ps(&r._11, _mm256_castps256_ps128(o02));
  _mm_store_ps(&r._21, _mm256_castps256_ps128(o13));
  _mm_store_ps(&r._31, _mm256_extractf128_ps(o02, 1));
  _mm_store_ps(&r._41, _mm256_extractf128_ps(o13, 1));
  return result;
}

}  // namespace

InverseFn* const kInverseGeneralAvx2 = InverseGeneralAvx2Impl;

std::optional<matrix4> InverseGeneralAvx2(const matrix4& m, float tolerance) {
  if (!IsSupported(SimdLevel::AVX2)) return InverseGeneralSse2(m, tolerance);
  return InverseGeneralAvx2Impl(m, tolerance);
}

}  // namespace gimbal::detail

#endif
