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
  return AxisAngle(point3::UnitZ, roll) * AxisAngle(point3::UnitX, pitch) *
         AxisAngle(point3::UnitY, yaw);
}

quat quat::FromMatrix(const matrix4& m) {
  const point3 r0 = m.GetN().Normalized(), r1 = m.GetO().Normalized(), r2 = m.GetA().Normalized();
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
  // In double: near-opposite directions make 1 + a.b cancel, which float cannot afford.
  const double fl =
      std::sqrt(double(from.x) * from.x + double(from.y) * from.y + double(from.z) * from.z);
  const double tl = std::sqrt(double(to.x) * to.x + double(to.y) * to.y + double(to.z) * to.z);
  if (!(fl > 0.0) || !(tl > 0.0)) return quat();
  const double ax = from.x / fl, ay = from.y / fl, az = from.z / fl;
  const double bx = to.x / tl, by = to.y / tl, bz = to.z / tl;
  const double d = ax * bx + ay * by + az * bz;
  double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
  double w = 1.0 + d;
  if (w < 1e-12) {
    // Opposite: rotate by pi about an axis perpendicular to `from`, the least aligned one.
    const bool useX = std::fabs(ax) < 0.9;
    cx = useX ? 0.0 : az;
    cy = useX ? az : 0.0;
    cz = useX ? -ay : -ax;
    w = 0.0;
  }
  // Half-way construction: q = (a x b, 1 + a.b) normalized is the shortest arc.
  const double n = std::sqrt(cx * cx + cy * cy + cz * cz + w * w);
  return {float(cx / n), float(cy / n), float(cz / n), float(w / n)};
}

// Matrices read as 4x4 tables here.
// clang-format off
matrix4 quat::ToMatrix() const {
  const float xx = x * x, yy = y * y, zz = z * z;
  const float xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
  // The transpose of the column-vector rotation matrix, i.e. row-vector form.
  return {1 - 2 * (yy + zz), 2 * (xy + wz),     2 * (xz - wy),     0,
          2 * (xy - wz),     1 - 2 * (xx + zz), 2 * (yz + wx),     0,
          2 * (xz + wy),     2 * (yz - wx),     1 - 2 * (xx + yy), 0,
          0,                 0,                 0,                 1};
}
// clang-format on

void quat::ToAxisAngle(point3& axis, float& theta) const {
  quat q = Normalized();
  if (q.w < 0.0f) q = -q;  // the same rotation, with the angle in [0, pi]
  // |(x, y, z)| = sin(theta / 2) without the cancellation of sqrt(1 - w^2) at small angles.
  const float s = point3(q.x, q.y, q.z).Mag();
  theta = 2.0f * std::atan2(s, q.w);
  axis = s > 0.0f ? point3(q.x, q.y, q.z) / s : point3::UnitX;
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
  const float sinTheta = std::sin(theta);  // not sqrt(1 - d^2): that cancels near d = 1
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
