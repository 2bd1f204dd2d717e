// Private to rt: the factory's entry to the BVH back end (bvh_accel.cpp).
#pragma once

#include <memory>

#include "gimbal/rt/accel.hpp"

namespace gimbal::detail {

std::unique_ptr<Accel> MakeBvhAccel(const Scene& scene, const AccelOptions& options);

}  // namespace gimbal::detail
