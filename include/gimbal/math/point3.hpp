// point3: the seed's 3D vector, used for points, directions and normals alike.
// Conventions (see CONVENTIONS.md): left-handed, +x right, +y up, +z forward; row vectors.
#pragma once

#include <cmath>
#include <iosfwd>
#include <limits>

#include "gimbal/math/scalar.hpp"

namespace gimbal {

struct point3 {
  float x = 0.0f, y = 0.0f, z = 0.0f;

  constexpr point3() = default;
  constexpr point3(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}

  constexpr float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }

  constexpr point3& operator+=(const point3& b) {
    x += b.x;
    y += b.y;
    z += b.z;
    return *this;
  }
  constexpr point3& operator-=(const point3& b) {
    x -= b.x;
    y -= b.y;
    z -= b.z;
    return *this;
  }
  constexpr point3& operator*=(float s) {
    x *= s;
    y *= s;
    z *= s;
    return *this;
  }
  constexpr point3& operator/=(float s) { return *this *= 1.0f / s; }

  constexpr float MagSquared() const { return x * x + y * y + z * z; }
  float Mag() const { return std::sqrt(MagSquared()); }

  // Scales to unit length. A zero-length vector is left unchanged (no NaN), and so are vectors
  // with an infinite or NaN component. Lengths whose square leaves float's range (beyond about
  // 1e19 or below 1e-19) are rescaled first, so they normalize too.
  point3& Normalize() {
    const float m2 = MagSquared();
    if (m2 >= std::numeric_limits<float>::min() && m2 <= std::numeric_limits<float>::max()) {
      *this *= 1.0f / std::sqrt(m2);
      return *this;
    }
    return NormalizeRescaled();
  }
  point3 Normalized() const {
    point3 r = *this;
    return r.Normalize();
  }

  // Normalize's slow path for squared lengths outside float's normal range.
  point3& NormalizeRescaled();

  // Constants are values, as color4::Black and matrix4::Identity are.
  static const point3 Zero, UnitX, UnitY, UnitZ;
};

inline constexpr point3 point3::Zero{0.0f, 0.0f, 0.0f};
inline constexpr point3 point3::UnitX{1.0f, 0.0f, 0.0f};
inline constexpr point3 point3::UnitY{0.0f, 1.0f, 0.0f};
inline constexpr point3 point3::UnitZ{0.0f, 0.0f, 1.0f};

constexpr point3 operator+(const point3& a, const point3& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
constexpr point3 operator-(const point3& a, const point3& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
constexpr point3 operator-(const point3& a) { return {-a.x, -a.y, -a.z}; }
constexpr point3 operator*(const point3& a, float s) { return {a.x * s, a.y * s, a.z * s}; }
constexpr point3 operator*(float s, const point3& a) { return a * s; }
constexpr point3 operator/(const point3& a, float s) { return a * (1.0f / s); }

// The seed's spelling: `a * b` is the dot product and `a ^ b` the cross product.
// Mind the precedence of ^ (lower than + and ==): write (a ^ b) in expressions.
constexpr float operator*(const point3& a, const point3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
constexpr point3 operator^(const point3& a, const point3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

constexpr float Dot(const point3& a, const point3& b) { return a * b; }
constexpr point3 Cross(const point3& a, const point3& b) { return a ^ b; }
// Component-wise product.
constexpr point3 Mul(const point3& a, const point3& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
constexpr point3 Min(const point3& a, const point3& b) {
  return {a.x < b.x ? a.x : b.x, a.y < b.y ? a.y : b.y, a.z < b.z ? a.z : b.z};
}
constexpr point3 Max(const point3& a, const point3& b) {
  return {a.x > b.x ? a.x : b.x, a.y > b.y ? a.y : b.y, a.z > b.z ? a.z : b.z};
}
constexpr point3 Lerp(const point3& a, const point3& b, float t) { return a + (b - a) * t; }
inline float Distance(const point3& a, const point3& b) { return (a - b).Mag(); }
constexpr float DistanceSquared(const point3& a, const point3& b) { return (a - b).MagSquared(); }

// Exact equality; use ApproxEqual for a tolerance.
constexpr bool operator==(const point3& a, const point3& b) {
  return a.x == b.x && a.y == b.y && a.z == b.z;
}
constexpr bool operator!=(const point3& a, const point3& b) { return !(a == b); }

// Each component within `tolerance` (absolute); false when any is NaN.
inline bool ApproxEqual(const point3& a, const point3& b, float tolerance = kEpsilon) {
  return ApproxEqual(a.x, b.x, tolerance) && ApproxEqual(a.y, b.y, tolerance) &&
         ApproxEqual(a.z, b.z, tolerance);
}

inline bool IsFinite(const point3& a) {
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

std::ostream& operator<<(std::ostream& os, const point3& p);

}  // namespace gimbal
