// Private: the SSE2 general inverse kernel behind detail::InverseGeneralSse2 (matrix4.cpp);
// matrix4_avx2.cpp pairs the same arrangement in 256-bit registers.
//
// Cofactors from 2x2 minors, arranged so that each row's three swizzles serve both its own
// cofactor row and the minors that other rows need: twelve shuffles for the cofactors, two for
// the determinant, eight for the final transpose.
#pragma once

#include <emmintrin.h>

#include <limits>

#include "gimbal/math/matrix4.hpp"

#define GIMBAL_INLINE inline __attribute__((always_inline))

namespace gimbal::detail {
namespace {

// a * b - c and a * b + c
GIMBAL_INLINE __m128 MulSub(__m128 a, __m128 b, __m128 c) {
  return _mm_sub_ps(_mm_mul_ps(a, b), c);
}
GIMBAL_INLINE __m128 MulAdd(__m128 a, __m128 b, __m128 c) {
  return _mm_add_ps(_mm_mul_ps(a, b), c);
}

enum class InverseStatus { kOk, kNeedsReference };

// Row swizzles (1,0,0,0), (2,2,1,1), (3,3,3,2): the column partners in each cofactor's
// expansion.
struct RowSwizzles {
  __m128 s1, s2, s3;
};

GIMBAL_INLINE RowSwizzles Swizzle(__m128 r) {
  return {_mm_shuffle_ps(r, r, _MM_SHUFFLE(0, 0, 0, 1)),
          _mm_shuffle_ps(r, r, _MM_SHUFFLE(1, 1, 2, 2)),
          _mm_shuffle_ps(r, r, _MM_SHUFFLE(2, 3, 3, 3))};
}

// Rows p and q's 2x2 minors M(a, b) = p[a] q[b] - p[b] q[a], in the three arrangements
// F1 = (M23, M23, M13, M12), F2 = (M13, M03, M03, M02), F3 = (M12, M02, M01, M01).
struct Minors3 {
  __m128 f1, f2, f3;
};

GIMBAL_INLINE Minors3 PairMinors(const RowSwizzles& p, const RowSwizzles& q) {
  return {MulSub(p.s2, q.s3, _mm_mul_ps(p.s3, q.s2)), MulSub(p.s1, q.s3, _mm_mul_ps(p.s3, q.s1)),
          MulSub(p.s1, q.s2, _mm_mul_ps(p.s2, q.s1))};
}

// A row's cofactors up to the alternating sign: expansion along that row's swizzles.
GIMBAL_INLINE __m128 Cofactors(const RowSwizzles& r, const Minors3& m) {
  return MulAdd(r.s3, m.f3, MulSub(r.s1, m.f1, _mm_mul_ps(r.s2, m.f2)));
}

// The exact Hadamard test, for matrices the AM-GM bound could not accept. Out of line and
// cold, so that the fast path keeps its registers.
__attribute__((noinline, cold)) bool HadamardHolds(const matrix4& m, float det2, float tolerance) {
  float rows = 1.0f;
  for (int r = 0; r < 4; ++r) {
    const float* v = m.Data() + 4 * r;
    rows *= v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3];
  }
  return det2 > tolerance * tolerance * rows && det2 >= std::numeric_limits<float>::min();
}

// Transposed cofactor rows times (+ - + -) / det for even rows and (- + - +) / det for odd.
GIMBAL_INLINE void ScaleAndStore(__m128 c0, __m128 c1, __m128 c2, __m128 c3, __m128 det,
                                 matrix4& out) {
  const __m128 even = _mm_div_ps(_mm_setr_ps(1.0f, -1.0f, 1.0f, -1.0f), det);
  const __m128 odd = _mm_xor_ps(even, _mm_set1_ps(-0.0f));
  _mm_store_ps(&out._11, _mm_mul_ps(c0, even));
  _mm_store_ps(&out._21, _mm_mul_ps(c1, odd));
  _mm_store_ps(&out._31, _mm_mul_ps(c2, even));
  _mm_store_ps(&out._41, _mm_mul_ps(c3, odd));
}

// The fast path accepts only a clearly invertible matrix whose determinant stayed in float's
// normal range; anything else goes to the scalar reference, which scales rows and decides.
GIMBAL_INLINE InverseStatus InverseCofactorSse(const matrix4& m, float tolerance, matrix4& out) {
  const __m128 r0 = _mm_load_ps(&m._11), r1 = _mm_load_ps(&m._21);
  const __m128 r2 = _mm_load_ps(&m._31), r3 = _mm_load_ps(&m._41);
  const RowSwizzles w0 = Swizzle(r0), w1 = Swizzle(r1), w2 = Swizzle(r2), w3 = Swizzle(r3);
  const Minors3 lower = PairMinors(w2, w3);  // rows 2, 3: for cofactor rows 0 and 1
  const Minors3 upper = PairMinors(w0, w1);  // rows 0, 1: for cofactor rows 2 and 3
  // Cofactor rows with signs (+ - + -) for rows 0 and 2, (- + - +) for rows 1 and 3, which the
  // final scale applies.
  __m128 c0 = Cofactors(w1, lower);
  __m128 c1 = Cofactors(w0, lower);
  __m128 c2 = Cofactors(w3, upper);
  __m128 c3 = Cofactors(w2, upper);

  // det = row 0 . its signed cofactors
  const __m128 d = _mm_mul_ps(_mm_xor_ps(r0, _mm_setr_ps(0.0f, -0.0f, 0.0f, -0.0f)), c0);
  const __m128 d2 = _mm_add_ps(d, _mm_shuffle_ps(d, d, _MM_SHUFFLE(1, 0, 3, 2)));
  const __m128 det = _mm_add_ps(d2, _mm_shuffle_ps(d2, d2, _MM_SHUFFLE(2, 3, 0, 1)));

  // Hadamard's bound: |det| <= product of the row lengths. By the AM-GM inequality that product
  // is at most (|M|_F^2 / 4)^2, which is cheap: most matrices pass against it. Only the rest
  // pay for the exact product (lane 0 throughout).
  const __m128 det2 = _mm_mul_ss(det, det);
  const __m128 tol2 = _mm_set_ss(tolerance * tolerance);
  const __m128 minNormal = _mm_set_ss(std::numeric_limits<float>::min());
  const __m128 squares = MulAdd(r3, r3, MulAdd(r2, r2, MulAdd(r1, r1, _mm_mul_ps(r0, r0))));
  const __m128 s2 = _mm_add_ps(squares, _mm_movehl_ps(squares, squares));
  const __m128 quarter = _mm_mul_ss(_mm_add_ss(s2, _mm_shuffle_ps(s2, s2, 1)), _mm_set_ss(0.25f));
  const __m128 quarter2 = _mm_mul_ss(quarter, quarter);
  const __m128 amgm = _mm_mul_ss(quarter2, quarter2);
  const __m128 clearly =
      _mm_and_ps(_mm_cmpgt_ss(det2, _mm_mul_ss(tol2, amgm)), _mm_cmpge_ss(det2, minNormal));
  _MM_TRANSPOSE4_PS(c0, c1, c2, c3);  // inverse = transpose(cofactors) / det
  if ((_mm_movemask_ps(clearly) & 1) != 0) {
    // Accepted against the AM-GM bound, whose finiteness keeps every entry below about 1.3e5,
    // so the cofactors stay below 1e17; with |det| >= 1e-19 the result cannot overflow.
    ScaleAndStore(c0, c1, c2, c3, det, out);
    return InverseStatus::kOk;
  }
  if (!HadamardHolds(m, _mm_cvtss_f32(det2), tolerance)) return InverseStatus::kNeedsReference;
  ScaleAndStore(c0, c1, c2, c3, det, out);
  // Here nothing bounds the entries: x * 0 is NaN exactly when x is infinite or NaN.
  const __m128 zero = _mm_setzero_ps();
  const __m128 probe = _mm_add_ps(
      _mm_add_ps(_mm_mul_ps(_mm_load_ps(&out._11), zero), _mm_mul_ps(_mm_load_ps(&out._21), zero)),
      _mm_add_ps(_mm_mul_ps(_mm_load_ps(&out._31), zero), _mm_mul_ps(_mm_load_ps(&out._41), zero)));
  if (_mm_movemask_ps(_mm_cmpunord_ps(probe, probe)) != 0) return InverseStatus::kNeedsReference;
  return InverseStatus::kOk;
}

}  // namespace
}  // namespace gimbal::detail

#undef GIMBAL_INLINE
