// The BVH's queries with AVX2: a leaf of two blocks has its eight triangles tested at once, with
// the lane steps of Triangles4 (bvh_traverse.hpp) in eight lanes; the nodes as in the SSE2 path.
// Compiled for the baseline ISA: only the functions marked GIMBAL_AVX2 use the wider
// instructions, and BvhAccel calls them only where the CPU has AVX2. No fused multiply-add (the
// target does not enable it), so every lane has the scalar test's bits.
#include <immintrin.h>

#include "bvh_avx2.hpp"
#include "bvh_traverse.hpp"

#define GIMBAL_AVX2 __attribute__((target("avx2")))
#define GIMBAL_AVX2_FLAT __attribute__((target("avx2"), flatten))

namespace gimbal::detail {
namespace {

GIMBAL_AVX2 inline __m256 Load8(const float* lo, const float* hi) {
  return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(lo)), _mm_load_ps(hi), 1);
}

struct Lanes8 {
  __m256 scaledT, det, v, w;
  int hit, special;
};

GIMBAL_AVX2 inline Lanes8 Triangles8(const TriBlock4* b, const TraceRay& tr) {
  const int kx = tr.w.kx, ky = tr.w.ky, kz = tr.w.kz;
  const __m256 ox = _mm256_set1_ps(tr.ok[0]), oy = _mm256_set1_ps(tr.ok[1]),
               oz = _mm256_set1_ps(tr.ok[2]);
  const __m256 sx = _mm256_set1_ps(tr.w.sx), sy = _mm256_set1_ps(tr.w.sy),
               sz = _mm256_set1_ps(tr.w.sz);
  __m256 X[3], Y[3], Z[3];
  for (int i = 0; i < 3; ++i) {
    const __m256 z = _mm256_sub_ps(Load8(b[0].p[i][kz], b[1].p[i][kz]), oz);
    X[i] =
        _mm256_sub_ps(_mm256_sub_ps(Load8(b[0].p[i][kx], b[1].p[i][kx]), ox), _mm256_mul_ps(sx, z));
    Y[i] =
        _mm256_sub_ps(_mm256_sub_ps(Load8(b[0].p[i][ky], b[1].p[i][ky]), oy), _mm256_mul_ps(sy, z));
    Z[i] = z;
  }
  const __m256 U = _mm256_sub_ps(_mm256_mul_ps(X[2], Y[1]), _mm256_mul_ps(Y[2], X[1]));
  const __m256 V = _mm256_sub_ps(_mm256_mul_ps(X[0], Y[2]), _mm256_mul_ps(Y[0], X[2]));
  const __m256 W = _mm256_sub_ps(_mm256_mul_ps(X[1], Y[0]), _mm256_mul_ps(Y[1], X[0]));
  const __m256 zero = _mm256_setzero_ps();
  const __m256 onEdge = _mm256_or_ps(
      _mm256_or_ps(_mm256_cmp_ps(U, zero, _CMP_EQ_OQ), _mm256_cmp_ps(V, zero, _CMP_EQ_OQ)),
      _mm256_cmp_ps(W, zero, _CMP_EQ_OQ));
  const __m256 nonNeg = _mm256_and_ps(
      _mm256_and_ps(_mm256_cmp_ps(U, zero, _CMP_GE_OQ), _mm256_cmp_ps(V, zero, _CMP_GE_OQ)),
      _mm256_cmp_ps(W, zero, _CMP_GE_OQ));
  const __m256 nonPos = _mm256_and_ps(
      _mm256_and_ps(_mm256_cmp_ps(U, zero, _CMP_LE_OQ), _mm256_cmp_ps(V, zero, _CMP_LE_OQ)),
      _mm256_cmp_ps(W, zero, _CMP_LE_OQ));
  const __m256 det = _mm256_add_ps(_mm256_add_ps(U, V), W);
  const __m256 inside =
      _mm256_and_ps(_mm256_or_ps(nonNeg, nonPos), _mm256_cmp_ps(det, zero, _CMP_NEQ_UQ));
  const __m256 scaledT = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(U, _mm256_mul_ps(sz, Z[0])),
                                                     _mm256_mul_ps(V, _mm256_mul_ps(sz, Z[1]))),
                                       _mm256_mul_ps(W, _mm256_mul_ps(sz, Z[2])));
  const __m256 signMask = _mm256_set1_ps(-0.0f);
  const __m256 inf = _mm256_set1_ps(std::numeric_limits<float>::infinity());
  const __m256 finite =
      _mm256_and_ps(_mm256_cmp_ps(_mm256_andnot_ps(signMask, det), inf, _CMP_LT_OQ),
                    _mm256_cmp_ps(_mm256_andnot_ps(signMask, scaledT), inf, _CMP_LT_OQ));
  const __m256 detSign = _mm256_and_ps(det, signMask);
  const __m256 absDet = _mm256_xor_ps(det, detSign), signedT = _mm256_xor_ps(scaledT, detSign);
  const __m256 inRange = _mm256_and_ps(
      _mm256_cmp_ps(signedT, _mm256_mul_ps(_mm256_set1_ps(tr.lo), absDet), _CMP_GE_OQ),
      _mm256_cmp_ps(signedT, _mm256_mul_ps(_mm256_set1_ps(tr.hi), absDet), _CMP_LE_OQ));
  Lanes8 out;
  out.special = _mm256_movemask_ps(_mm256_or_ps(onEdge, _mm256_andnot_ps(finite, inside)));
  out.hit = _mm256_movemask_ps(
      _mm256_andnot_ps(onEdge, _mm256_and_ps(_mm256_and_ps(inside, finite), inRange)));
  out.scaledT = scaledT;
  out.det = det;
  out.v = V;
  out.w = W;
  return out;
}

struct Avx2Kernels {
  GIMBAL_AVX2 static int Nodes(const BvhNode4& n, const TraceRay& tr, float tNear[4]) {
    return NodesSse(n, tr, tNear);
  }

  GIMBAL_AVX2 static void LeafClosest(const TriBlock4* b, uint32_t blocks, TraceRay& tr,
                                      Best& best) {
    if (blocks != 2) {
      Sse2Kernels::LeafClosest(b, blocks, tr, best);
      return;
    }
    const Lanes8 l = Triangles8(b, tr);
    if (!(l.hit | l.special)) return;
    alignas(32) float scaledT[8], det[8], v[8], w[8];
    _mm256_store_ps(scaledT, l.scaledT);
    _mm256_store_ps(det, l.det);
    _mm256_store_ps(v, l.v);
    _mm256_store_ps(w, l.w);
    // The second block's lanes are checked against the range the first one narrowed.
    TakeLanes(b[0], l.hit & 15, l.special & 15, scaledT, det, v, w, tr, best);
    TakeLanes(b[1], l.hit >> 4, l.special >> 4, scaledT + 4, det + 4, v + 4, w + 4, tr, best);
  }

  GIMBAL_AVX2 static bool LeafAny(const TriBlock4* b, uint32_t blocks, const TraceRay& tr) {
    if (blocks != 2) return Sse2Kernels::LeafAny(b, blocks, tr);
    const Lanes8 l = Triangles8(b, tr);
    if (l.hit) return true;
    for (int lane = 0; lane < 8; ++lane)
      if ((l.special & (1 << lane)) && IntersectP(tr.r, tr.w, b[lane >> 2].Triangle(lane & 3)))
        return true;
    return false;
  }
};

}  // namespace

GIMBAL_AVX2_FLAT bool BvhIntersectAvx2(const Bvh4& bvh, const BvhInstance* instances, const ray3& r,
                                       hit3& hit) {
  return Closest<Avx2Kernels>(bvh, instances, r, hit);
}

GIMBAL_AVX2_FLAT bool BvhIntersectPAvx2(const Bvh4& bvh, const BvhInstance* instances,
                                        const ray3& r) {
  return Any<Avx2Kernels>(bvh, instances, r);
}

}  // namespace gimbal::detail
