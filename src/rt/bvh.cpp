// The BVH's queries: the scalar reference and the SSE2 path, and the dispatch to the AVX2 one.
#include "bvh.hpp"

#include "bvh_avx2.hpp"
#include "bvh_traverse.hpp"

namespace gimbal::detail {

bool BvhIntersect(const Bvh4& bvh, const BvhInstance* instances, const ray3& r, BvhPath path,
                  hit3& hit) {
  switch (path) {
    case BvhPath::Scalar:
      return Closest<ScalarKernels>(bvh, instances, r, hit);
    case BvhPath::Sse2:
      return Closest<Sse2Kernels>(bvh, instances, r, hit);
    case BvhPath::Avx2:
      return BvhIntersectAvx2(bvh, instances, r, hit);
  }
  return false;
}

bool BvhIntersectP(const Bvh4& bvh, const BvhInstance* instances, const ray3& r, BvhPath path) {
  switch (path) {
    case BvhPath::Scalar:
      return Any<ScalarKernels>(bvh, instances, r);
    case BvhPath::Sse2:
      return Any<Sse2Kernels>(bvh, instances, r);
    case BvhPath::Avx2:
      return BvhIntersectPAvx2(bvh, instances, r);
  }
  return false;
}

}  // namespace gimbal::detail
