// SetupGeometry eight triangles at a time with AVX2. Compiled for the baseline ISA: only the
// function marked GIMBAL_AVX2 uses the wider instructions, and the renderer calls it only where
// the CPU has AVX2. Every value repeats the scalar operations: integers exactly, doubles and
// floats in the same order, with no fused multiply-add (the target does not enable them).
#include <immintrin.h>

#include <cstdint>

#include "setup.hpp"

#if defined(__x86_64__)

#define GIMBAL_AVX2 __attribute__((target("avx2")))

namespace gimbal::detail {
namespace {

GIMBAL_AVX2 inline __m256i Load8(const int32_t* p) {
  return _mm256_load_si256(reinterpret_cast<const __m256i*>(p));
}

}  // namespace

GIMBAL_AVX2 int SetupGeometryAvx2(const Geometry8& in, int width, int height, TriSetup out[8]) {
  const __m256i X[3] = {Load8(in.X[0]), Load8(in.X[1]), Load8(in.X[2])};
  const __m256i Y[3] = {Load8(in.Y[0]), Load8(in.Y[1]), Load8(in.Y[2])};
  const __m256i minX = _mm256_min_epi32(_mm256_min_epi32(X[0], X[1]), X[2]);
  const __m256i maxX = _mm256_max_epi32(_mm256_max_epi32(X[0], X[1]), X[2]);
  const __m256i minY = _mm256_min_epi32(_mm256_min_epi32(Y[0], Y[1]), Y[2]);
  const __m256i maxY = _mm256_max_epi32(_mm256_max_epi32(Y[0], Y[1]), Y[2]);
  const __m256i up = _mm256_set1_epi32(kSubPixel - 1 - kSubPixel / 2);
  const __m256i down = _mm256_set1_epi32(kSubPixel / 2), zero = _mm256_setzero_si256();
  const __m256i x0 =
      _mm256_max_epi32(zero, _mm256_srai_epi32(_mm256_add_epi32(minX, up), kSubPixelBits));
  const __m256i x1 = _mm256_min_epi32(
      _mm256_set1_epi32(width - 1), _mm256_srai_epi32(_mm256_sub_epi32(maxX, down), kSubPixelBits));
  const __m256i y0 =
      _mm256_max_epi32(zero, _mm256_srai_epi32(_mm256_add_epi32(minY, up), kSubPixelBits));
  const __m256i y1 =
      _mm256_min_epi32(_mm256_set1_epi32(height - 1),
                       _mm256_srai_epi32(_mm256_sub_epi32(maxY, down), kSubPixelBits));
  const __m256i empty = _mm256_or_si256(_mm256_cmpgt_epi32(x0, x1), _mm256_cmpgt_epi32(y0, y1));
  const int live = ~_mm256_movemask_ps(_mm256_castsi256_ps(empty)) & 0xFF;
  const __m256i side = _mm256_set1_epi32(64 * kSubPixel);
  const __m256i small = _mm256_and_si256(_mm256_cmpgt_epi32(side, _mm256_sub_epi32(maxX, minX)),
                                         _mm256_cmpgt_epi32(side, _mm256_sub_epi32(maxY, minY)));

  // Edges: A = Y[a] - Y[b] and B = X[b] - X[a] fit in 32 bits; c = -(A X[a] + B Y[a]) - bias
  // in 64, from the even lanes' products and the odd lanes' (shifted down).
  alignas(32) int32_t A[3][8], B[3][8];
  alignas(32) int64_t cEven[3][4], cOdd[3][4];
  const int ea[3] = {1, 2, 0}, eb[3] = {2, 0, 1};
  const __m256i one = _mm256_set1_epi32(1), low = _mm256_set1_epi64x(0xFFFFFFFF);
  for (int e = 0; e < 3; ++e) {
    const __m256i xa = X[ea[e]], ya = Y[ea[e]];
    const __m256i a = _mm256_sub_epi32(ya, Y[eb[e]]), b = _mm256_sub_epi32(X[eb[e]], xa);
    const __m256i topLeft =
        _mm256_or_si256(_mm256_cmpgt_epi32(a, zero),
                        _mm256_and_si256(_mm256_cmpeq_epi32(a, zero), _mm256_cmpgt_epi32(b, zero)));
    const __m256i bias = _mm256_andnot_si256(topLeft, one);  // 0 or 1 per 32-bit lane
    const __m256i even = _mm256_add_epi64(_mm256_mul_epi32(a, xa), _mm256_mul_epi32(b, ya));
    const __m256i odd =
        _mm256_add_epi64(_mm256_mul_epi32(_mm256_srli_epi64(a, 32), _mm256_srli_epi64(xa, 32)),
                         _mm256_mul_epi32(_mm256_srli_epi64(b, 32), _mm256_srli_epi64(ya, 32)));
    _mm256_store_si256(reinterpret_cast<__m256i*>(A[e]), a);
    _mm256_store_si256(reinterpret_cast<__m256i*>(B[e]), b);
    _mm256_store_si256(reinterpret_cast<__m256i*>(cEven[e]),
                       _mm256_sub_epi64(_mm256_sub_epi64(_mm256_setzero_si256(), even),
                                        _mm256_and_si256(bias, low)));
    _mm256_store_si256(reinterpret_cast<__m256i*>(cOdd[e]),
                       _mm256_sub_epi64(_mm256_sub_epi64(_mm256_setzero_si256(), odd),
                                        _mm256_srli_epi64(bias, 32)));
  }

  // Planes, four lanes of doubles at a time.
  alignas(32) float refX[8], refY[8], bA0[8], bB0[8], bA1[8], bB1[8], zA[8], zB[8];
  const __m256d scale = _mm256_set1_pd(1.0 / kSubPixel);
  for (int h = 0; h < 2; ++h) {
    __m256d fx[3], fy[3], z[3];
    for (int k = 0; k < 3; ++k) {
      fx[k] = _mm256_mul_pd(
          _mm256_cvtepi32_pd(_mm_load_si128(reinterpret_cast<const __m128i*>(in.X[k] + 4 * h))),
          scale);
      fy[k] = _mm256_mul_pd(
          _mm256_cvtepi32_pd(_mm_load_si128(reinterpret_cast<const __m128i*>(in.Y[k] + 4 * h))),
          scale);
      z[k] = _mm256_cvtps_pd(_mm_load_ps(in.z[k] + 4 * h));
    }
    const __m256d areaD =
        _mm256_sub_pd(_mm256_mul_pd(_mm256_sub_pd(fx[1], fx[0]), _mm256_sub_pd(fy[2], fy[0])),
                      _mm256_mul_pd(_mm256_sub_pd(fy[1], fy[0]), _mm256_sub_pd(fx[2], fx[0])));
    const __m256d inv = _mm256_div_pd(_mm256_set1_pd(1.0), areaD);
    const __m256d a1 = _mm256_mul_pd(_mm256_sub_pd(fy[2], fy[0]), inv);
    const __m256d b1 = _mm256_mul_pd(_mm256_sub_pd(fx[0], fx[2]), inv);
    const __m256d a2 = _mm256_mul_pd(_mm256_sub_pd(fy[0], fy[1]), inv);
    const __m256d b2 = _mm256_mul_pd(_mm256_sub_pd(fx[1], fx[0]), inv);
    const __m256d dz1 = _mm256_sub_pd(z[1], z[0]), dz2 = _mm256_sub_pd(z[2], z[0]);
    _mm_store_ps(refX + 4 * h, _mm256_cvtpd_ps(fx[0]));
    _mm_store_ps(refY + 4 * h, _mm256_cvtpd_ps(fy[0]));
    _mm_store_ps(bA0 + 4 * h, _mm256_cvtpd_ps(a1));
    _mm_store_ps(bB0 + 4 * h, _mm256_cvtpd_ps(b1));
    _mm_store_ps(bA1 + 4 * h, _mm256_cvtpd_ps(a2));
    _mm_store_ps(bB1 + 4 * h, _mm256_cvtpd_ps(b2));
    _mm_store_ps(zA + 4 * h,
                 _mm256_cvtpd_ps(_mm256_add_pd(_mm256_mul_pd(dz1, a1), _mm256_mul_pd(dz2, a2))));
    _mm_store_ps(zB + 4 * h,
                 _mm256_cvtpd_ps(_mm256_add_pd(_mm256_mul_pd(dz1, b1), _mm256_mul_pd(dz2, b2))));
  }

  alignas(32) int32_t bx0[8], bx1[8], by0[8], by1[8], smallLane[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(bx0), x0);
  _mm256_store_si256(reinterpret_cast<__m256i*>(bx1), x1);
  _mm256_store_si256(reinterpret_cast<__m256i*>(by0), y0);
  _mm256_store_si256(reinterpret_cast<__m256i*>(by1), y1);
  _mm256_store_si256(reinterpret_cast<__m256i*>(smallLane), small);
  for (int k = 0; k < 8; ++k) {
    if ((live & (1 << k)) == 0) continue;
    TriSetup& t = out[k];
    for (int e = 0; e < 3; ++e) {
      t.a[e] = A[e][k];
      t.b[e] = B[e][k];
      t.c[e] = k % 2 == 0 ? cEven[e][k / 2] : cOdd[e][k / 2];
    }
    t.minX = static_cast<int16_t>(bx0[k]);
    t.maxX = static_cast<int16_t>(bx1[k]);
    t.minY = static_cast<int16_t>(by0[k]);
    t.maxY = static_cast<int16_t>(by1[k]);
    t.refX = refX[k];
    t.refY = refY[k];
    t.z0 = in.z[0][k];
    t.zA = zA[k];
    t.zB = zB[k];
    t.bA[0] = bA0[k];
    t.bB[0] = bB0[k];
    t.bA[1] = bA1[k];
    t.bB[1] = bB1[k];
    t.small = smallLane[k] != 0;
  }
  return live;
}

}  // namespace gimbal::detail

#endif
