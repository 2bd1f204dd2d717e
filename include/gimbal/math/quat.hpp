// quat: unit quaternions for rotations, the cure for gimbal lock.
// Stored (x, y, z, w) like D3DXQUATERNION: w = cos(theta/2), (x, y, z) = axis * sin(theta/2).
// The product follows the row-vector convention: `a * b` rotates by a, then by b, so that
// (a * b).ToMatrix() == a.ToMatrix() * b.ToMatrix() (D3DXQuaternionMultiply's order; in
// Hamilton's notation it is b a).
#pragma once

#include <iosfwd>

#include "gimbal/math/matrix4.hpp"
#include "gimbal/math/point3.hpp"

namespace gimbal {

struct quat {
  float x = 0.0f, y = 0.0f, z = 0.0f, w = 1.0f;

  constexpr quat() = default;
  constexpr quat(float x_, float y_, float z_, float w_) : x(x_), y(y_), z(z_), w(w_) {}

  // Rotation by theta about `axis` (normalized here; a zero axis gives the identity).
  static quat AxisAngle(const point3& axis, float theta);
  // Same order as matrix4::YawPitchRollZXY: roll about z, then pitch about x, then yaw about y.
  static quat YawPitchRollZXY(float yaw, float pitch, float roll);
  // The rotation part of `m`. Each of the first three rows is normalized first, so matrices
  // built as scale * rotation * translation give their rotation. Reflections have none.
  static quat FromMatrix(const matrix4& m);
  // Shortest-arc rotation taking direction `from` to direction `to` (any lengths). Opposite
  // directions rotate by pi about an axis perpendicular to `from`; zero input gives identity.
  static quat FromTo(const point3& from, const point3& to);

  matrix4 ToMatrix() const;
  // Axis (unit) and angle in [0, pi] (q and -q are the same rotation; the axis flips to keep
  // the angle there). The identity gives axis +x, angle 0.
  void ToAxisAngle(point3& axis, float& theta) const;

  constexpr quat Conjugate() const { return {-x, -y, -z, w}; }
  // Inverse rotation; for unit quaternions equal to the conjugate. Zero stays zero.
  quat Inverse() const;
  constexpr float MagSquared() const { return x * x + y * y + z * z + w * w; }
  float Mag() const;
  // Scales to unit length; a zero quaternion becomes the identity (no NaN).
  quat& Normalize();
  quat Normalized() const {
    quat q = *this;
    return q.Normalize();
  }

  // Rotates `v`; equals v * ToMatrix() for a unit quaternion.
  point3 Rotate(const point3& v) const;
};

// a then b (see the header comment).
constexpr quat operator*(const quat& a, const quat& b) {
  // Hamilton product b a.
  return {
      b.w * a.x + b.x * a.w + b.y * a.z - b.z * a.y, b.w * a.y - b.x * a.z + b.y * a.w + b.z * a.x,
      b.w * a.z + b.x * a.y - b.y * a.x + b.z * a.w, b.w * a.w - b.x * a.x - b.y * a.y - b.z * a.z};
}
constexpr quat operator*(const quat& q, float s) { return {q.x * s, q.y * s, q.z * s, q.w * s}; }
constexpr quat operator+(const quat& a, const quat& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w};
}
constexpr quat operator-(const quat& q) { return {-q.x, -q.y, -q.z, -q.w}; }
constexpr float Dot(const quat& a, const quat& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
}

// Spherical interpolation along the shorter arc (q and -q are the same rotation, so the
// sign of b is flipped when the two lie more than 90 degrees apart in 4D). Returns a unit
// quaternion for unit inputs; falls back to normalized lerp when the inputs nearly coincide.
quat Slerp(const quat& a, const quat& b, float t);
// Normalized linear interpolation along the shorter arc: cheaper, not constant speed.
quat Nlerp(const quat& a, const quat& b, float t);

constexpr bool operator==(const quat& a, const quat& b) {
  return a.x == b.x && a.y == b.y && a.z == b.z && a.w == b.w;
}
bool ApproxEqual(const quat& a, const quat& b, float tolerance = kEpsilon);
// True when a and b are the same rotation within `tolerance` (q and -q both match).
bool SameRotation(const quat& a, const quat& b, float tolerance = kEpsilon);

std::ostream& operator<<(std::ostream& os, const quat& q);

}  // namespace gimbal
