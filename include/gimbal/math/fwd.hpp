// Forward declarations of the math types, for headers that only name them.
#pragma once

namespace gimbal {
struct point3;
struct point4;
struct matrix4;
struct quat;
struct plane3;
struct bSphere3;
struct aabb3;
struct ray3;
struct hit3;
struct triangle3;
struct WatertightRay;
struct color3;
struct color4;
enum class PlaneSide;
}  // namespace gimbal
