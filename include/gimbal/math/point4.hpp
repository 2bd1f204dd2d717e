// point4: homogeneous coordinates (clip space, planes as 4-vectors).
#pragma once

#include <cmath>
#include <iosfwd>

#include "gimbal/math/point3.hpp"

namespace gimbal {

struct point4 {
  float x = 0.0f, y = 0.0f, z = 0.0f, w = 0.0f;

  constexpr point4() = default;
  constexpr point4(float x_, float y_, float z_, float w_) : x(x_), y(y_), z(z_), w(w_) {}
  constexpr point4(const point3& p, float w_) : x(p.x), y(p.y), z(p.z), w(w_) {}

  constexpr float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : (i == 2 ? z : w)); }
  constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : (i == 2 ? z : w)); }

  constexpr point3 Xyz() const { return {x, y, z}; }
  // The perspective divide: (x/w, y/w, z/w). Undefined for w == 0 (points at infinity).
  constexpr point3 Project() const { return {x / w, y / w, z / w}; }

  constexpr point4& operator+=(const point4& b) {
    x += b.x;
    y += b.y;
    z += b.z;
    w += b.w;
    return *this;
  }
  constexpr point4& operator-=(const point4& b) {
    x -= b.x;
    y -= b.y;
    z -= b.z;
    w -= b.w;
    return *this;
  }
  constexpr point4& operator*=(float s) {
    x *= s;
    y *= s;
    z *= s;
    w *= s;
    return *this;
  }
};

constexpr point4 operator+(const point4& a, const point4& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w};
}
constexpr point4 operator-(const point4& a, const point4& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z, a.w - b.w};
}
constexpr point4 operator-(const point4& a) { return {-a.x, -a.y, -a.z, -a.w}; }
constexpr point4 operator*(const point4& a, float s) {
  return {a.x * s, a.y * s, a.z * s, a.w * s};
}
constexpr point4 operator*(float s, const point4& a) { return a * s; }
// 4D dot product.
constexpr float operator*(const point4& a, const point4& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
}
constexpr point4 Lerp(const point4& a, const point4& b, float t) { return a + (b - a) * t; }

constexpr bool operator==(const point4& a, const point4& b) {
  return a.x == b.x && a.y == b.y && a.z == b.z && a.w == b.w;
}
constexpr bool operator!=(const point4& a, const point4& b) { return !(a == b); }

inline bool ApproxEqual(const point4& a, const point4& b, float tolerance = kEpsilon) {
  return ApproxEqual(a.x, b.x, tolerance) && ApproxEqual(a.y, b.y, tolerance) &&
         ApproxEqual(a.z, b.z, tolerance) && ApproxEqual(a.w, b.w, tolerance);
}

std::ostream& operator<<(std::ostream& os, const point4& p);

}  // namespace gimbal
