// Private to rt: the BVH's AVX2 queries (bvh_avx2.cpp), for CPUs that have AVX2 only.
#pragma once

#include "bvh.hpp"

namespace gimbal::detail {

bool BvhIntersectAvx2(const Bvh4& bvh, const BvhInstance* instances, const ray3& r, hit3& hit);
bool BvhIntersectPAvx2(const Bvh4& bvh, const BvhInstance* instances, const ray3& r);

}  // namespace gimbal::detail
