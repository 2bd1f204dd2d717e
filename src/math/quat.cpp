// Quaternion conversions and interpolation.
#include "gimbal/math/quat.hpp"

#include <cmath>
#include <ostream>

namespace gimbal {

quat quat::AxisAngle(const point3& axis, float theta) {
  const float len2 = axis.MagSquared();
  if (!(len2 > 0.0f)) return quat();
  const float s = std::sin(0.5f * theta) / std::sqrt(len2);
  return {axis.x * s, axis.y * s, axis.z * s, std::cos(0.5f * theta)};
}

quat quat::YawPitchRollZXY(float yaw, float pitch, float roll) {
  return AxisAngle(point3::UnitZ(), roll) * AxisAngle(point3::UnitX(), pitch) *
         AxisAngle(point3::UnitY(), yaw);
}

quat quat::FromMatrix(const matrix4& m) {
  const point3 r0 = m.GetN().Normalized(), r1 = m.GetO().Normalized(),
               r2 = m.GetA().Normalized();
  // Row-vector matrix R^T of the column rotation R: R(i, j) = r_j[i].
  const float m00 = r0.x, m11 = r1.y, m22 = r2.z;
  const float trace = m00 + m11 + m22;
  quat q;
  // Shepperd: divide by the largest of the four candidates for accuracy near 180 degrees.
  if (trace > 0.0f) {
    const float s = 2.0f * std::sqrt(trace + 1.0f);
    q = {(r1.z - r2.y) / s, (r2.x - r0.z) / s, (r0.y - r1.x) / s, 0.25f * s};
  } else if (m00 >= m11 && m00 >= m22) {
    const float s = 2.0f * std::sqrt(std::fmax(1.0f + m00 - m11 - m22, 0.0f));
    if (!(s > 0.0f)) return quat();
    q = {0.25f * s, (r0.y + r1.x) / s, (r0.z + r2.x) / s, (r1.z - r2.y) / s};
  } else if (m11 >= m22) {
    const float s = 2.0f * std::sqrt(std::fmax(1.0f + m11 - m00 - m22, 0.0f));
    if (!(s > 0.0f)) return quat();
    q = {(r0.y + r1.x) / s, 0.25f * s, (r1.z + r2.y) / s, (r2.x - r0.z) / s};
  } else {
    const float s = 2.0f * std::sqrt(std::fmax(1.0f + m22 - m00 - m11, 0.0f));
    if (!(s > 0.0f)) return quat();
    q = {(r0.z + r2.x) / s, (r1.z + r2.y) / s, 0.25f * s, (r0.y - r1.x) / s};
  }
  return q.Normalize();
}

quat quat::FromTo(const point3& from, const point3& to) {
  const point3 a = from.Normalized(), b = to.Normalized();
  if (!(a.MagSquared() > 0.0f) || !(b.MagSquared() > 0.0f)) return quat();
  const float d = a * b;
  if (d < -0.999999f) {
    // Opposite: any perpendicular axis works; take the one least aligned with `a`.
    point3 axis = a ^ (std::fabs(a.x) < 0.9f ? point3::UnitX() : point3::UnitY());
    axis.Normalize();
    return {axis.x, axis.y, axis.z, 0.0f};
  }
  // Half-way construction: q = (a x b, 1 + a.b) normalized, exact for the shortest arc.
  const point3 c = a ^ b;
  return quat(c.x, c.y, c.z, 1.0f + d).Normalize();
}

matrix4 quat::ToMatrix() const {
  const float xx = x * x, yy = y * y, zz = z * z;
  const float xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
  // The transpose of the column-vector rotation matrix, i.e. row-vector form.
  return {1 - 2 * (yy + zz), 2 * (xy + wz),     2 * (xz - wy),     0,
          2 * (xy - wz),     1 - 2 * (xx + zz), 2 * (yz + wx),     0,
          2 * (xz + wy),     2 * (yz - wx),     1 - 2 * (xx + yy), 0,
          0,                 0,                 0,                 1};
}

void quat::ToAxisAngle(point3& axis, float& theta) const {
  const quat q = Normalized();
  const float s = std::sqrt(std::fmax(0.0f, 1.0f - q.w * q.w));
  theta = 2.0f * std::atan2(s, q.w);
  axis = s > 1e-7f ? point3(q.x, q.y, q.z) / s : point3::UnitX();
}

quat quat::Inverse() const {
  const float m2 = MagSquared();
  if (!(m2 > 0.0f)) return {0, 0, 0, 0};
  return Conjugate() * (1.0f / m2);
}

float quat::Mag() const { return std::sqrt(MagSquared()); }

quat& quat::Normalize() {
  const float m2 = MagSquared();
  if (m2 > 0.0f) {
    *this = *this * (1.0f / std::sqrt(m2));
  } else {
    *this = quat();
  }
  return *this;
}

point3 quat::Rotate(const point3& v) const {
  // v + 2 u x (u x v + w v), u = (x, y, z): the Hamilton q v q* without building a matrix.
  const point3 u(x, y, z);
  const point3 t = (u ^ v) * 2.0f;
  return v + t * w + (u ^ t);
}

quat Slerp(const quat& a, const quat& b, float t) {
  float d = Dot(a, b);
  quat end = b;
  if (d < 0.0f) {
    d = -d;
    end = -b;
  }
  if (d > 0.9995f) return Nlerp(a, end, t);  // nearly equal: sin(theta) is too small to divide by
  const float theta = std::acos(d);
  const float sinTheta = std::sqrt(1.0f - d * d);
  const float wa = std::sin((1.0f - t) * theta) / sinTheta;
  const float wb = std::sin(t * theta) / sinTheta;
  return a * wa + end * wb;
}

quat Nlerp(const quat& a, const quat& b, float t) {
  const quat end = Dot(a, b) < 0.0f ? -b : b;
  return (a * (1.0f - t) + end * t).Normalize();
}

bool ApproxEqual(const quat& a, const quat& b, float tolerance) {
  return ApproxEqual(a.x, b.x, tolerance) && ApproxEqual(a.y, b.y, tolerance) &&
         ApproxEqual(a.z, b.z, tolerance) && ApproxEqual(a.w, b.w, tolerance);
}

bool SameRotation(const quat& a, const quat& b, float tolerance) {
  return ApproxEqual(a, b, tolerance) || ApproxEqual(a, -b, tolerance);
}

std::ostream& operator<<(std::ostream& os, const quat& q) {
  return os << "(" << q.x << ", " << q.y << ", " << q.z << ", " << q.w << ")";
}

}  // namespace gimbal
