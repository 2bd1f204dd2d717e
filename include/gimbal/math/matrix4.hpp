// matrix4: the seed's 4x4 matrix in Direct3D's row-vector convention.
//
//   v' = v * M            concatenation reads left to right: world * view * projection
//   _11 _12 _13 _14       row 1: the n axis (object x in world space)
//   _21 _22 _23 _24       row 2: the o axis (object y)
//   _31 _32 _33 _34       row 3: the a axis (object z)
//   _41 _42 _43 _44       row 4: the location p (translation)
//
// Left-handed, angles in radians, clip-space depth in [0, 1]. The 16 floats sit in memory where
// a column-major, column-vector GLM mat4 of the same transform keeps them.
#pragma once

#include <cmath>
#include <iosfwd>
#include <limits>
#include <optional>

#include "gimbal/math/point3.hpp"
#include "gimbal/math/point4.hpp"

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#define GIMBAL_MATH_SSE2 1
#else
#define GIMBAL_MATH_SSE2 0
#endif

namespace gimbal {

class normalMatrix;

struct alignas(16) matrix4 {
  float _11, _12, _13, _14;
  float _21, _22, _23, _24;
  float _31, _32, _33, _34;
  float _41, _42, _43, _44;

  // Matrices read as 4x4 tables here.
  // clang-format off
  // Default construction gives the identity.
  constexpr matrix4()
      : _11(1), _12(0), _13(0), _14(0), _21(0), _22(1), _23(0), _24(0),
        _31(0), _32(0), _33(1), _34(0), _41(0), _42(0), _43(0), _44(1) {}
  // Row-major: the arguments are read row by row, exactly as the fields are named.
  constexpr matrix4(float in11, float in12, float in13, float in14,
                    float in21, float in22, float in23, float in24,
                    float in31, float in32, float in33, float in34,
                    float in41, float in42, float in43, float in44)
      : _11(in11), _12(in12), _13(in13), _14(in14), _21(in21), _22(in22), _23(in23), _24(in24),
        _31(in31), _32(in32), _33(in33), _34(in34), _41(in41), _42(in42), _43(in43), _44(in44) {}
  // clang-format on

  static const matrix4 Identity;

  // Leaves the entries uninitialized, for code that writes all 16 right away.
  struct NoInit {};
  explicit matrix4(NoInit) {}

  // Row-major access to the 16 floats (row * 4 + column).
  float* Data() { return &_11; }
  const float* Data() const { return &_11; }
  float& operator()(int row, int col) { return Data()[row * 4 + col]; }
  float operator()(int row, int col) const { return Data()[row * 4 + col]; }
  point4 Row(int row) const {
    const float* r = Data() + row * 4;
    return {r[0], r[1], r[2], r[3]};
  }
  void SetRow(int row, const point4& v) {
    float* r = Data() + row * 4;
    r[0] = v.x;
    r[1] = v.y;
    r[2] = v.z;
    r[3] = v.w;
  }

  // The seed's axis accessors: n, o, a are rows 1..3, the location is row 4.
  point3 GetN() const { return {_11, _12, _13}; }
  point3 GetO() const { return {_21, _22, _23}; }
  point3 GetA() const { return {_31, _32, _33}; }
  point3 GetLoc() const { return {_41, _42, _43}; }
  void SetN(const point3& v) {
    _11 = v.x;
    _12 = v.y;
    _13 = v.z;
  }
  void SetO(const point3& v) {
    _21 = v.x;
    _22 = v.y;
    _23 = v.z;
  }
  void SetA(const point3& v) {
    _31 = v.x;
    _32 = v.y;
    _33 = v.z;
  }
  void SetLoc(const point3& v) {
    _41 = v.x;
    _42 = v.y;
    _43 = v.z;
  }

  // The seed's in-place builders; each overwrites the whole matrix.
  void ToIdentity() { *this = matrix4(); }
  void ToTranslation(const point3& p) { *this = Translation(p); }
  void ToXRot(float theta) { *this = XRot(theta); }
  void ToYRot(float theta) { *this = YRot(theta); }
  void ToZRot(float theta) { *this = ZRot(theta); }
  void ToAxisAngle(const point3& axis, float theta) { *this = AxisAngle(axis, theta); }
  void ToScale(const point3& s) { *this = Scale(s); }
  void ToObjectLookAt(const point3& loc, const point3& lookAt, const point3& up = point3::UnitY) {
    *this = ObjectLookAt(loc, lookAt, up);
  }
  void ToCameraLookAt(const point3& loc, const point3& lookAt, const point3& up = point3::UnitY) {
    *this = CameraLookAt(loc, lookAt, up);
  }
  // The seed's fast inverse: valid only for rotations, reflections and translations (rigid
  // matrices). It transposes the 3x3 part, so it is wrong for scale, shear or projection:
  // use InverseGeneral for those.
  void ToInverse(const matrix4& in) { *this = Inverse(in); }
  static matrix4 Inverse(const matrix4& in);

  static matrix4 Translation(const point3& p);
  static matrix4 XRot(float theta);
  static matrix4 YRot(float theta);
  static matrix4 ZRot(float theta);
  // Rotation by theta about `axis` (normalized here; a zero axis gives the identity).
  static matrix4 AxisAngle(const point3& axis, float theta);
  static matrix4 Scale(const point3& s);
  static matrix4 Scale(float s) { return Scale(point3(s, s, s)); }
  // Applies roll about z, then pitch about x, then yaw about y:
  // ZRot(roll) * XRot(pitch) * YRot(yaw), as D3DXMatrixRotationYawPitchRoll.
  static matrix4 YawPitchRollZXY(float yaw, float pitch, float roll);

  // Object to world: rows n, o, a with a = normalize(lookAt - loc), o = up made orthogonal to a,
  // n = o ^ a, and loc in row 4. The object's +z looks at `lookAt`.
  // Degenerate input never yields NaN (for finite arguments):
  //  - lookAt == loc: the view direction falls back to +z;
  //  - up zero or within about 1e-5 radians of the view direction: up falls back to +y, or to
  //    +z when the view direction is itself along y.
  static matrix4 ObjectLookAt(const point3& loc, const point3& lookAt,
                              const point3& up = point3::UnitY);
  // World to view: the rigid inverse of ObjectLookAt (same fallbacks); equals
  // D3DXMatrixLookAtLH. The target lands on the +z axis of view space.
  static matrix4 CameraLookAt(const point3& loc, const point3& lookAt,
                              const point3& up = point3::UnitY);

  // D3DXMatrixPerspectiveFovLH: vertical field of view, aspect = width / height; view-space
  // z = zn maps to depth 0 and z = zf to depth 1, and w' = z. Requires 0 < fovY < pi,
  // aspect > 0 and zn != zf.
  static matrix4 PerspectiveFovLH(float fovY, float aspect, float zn, float zf);
  // The seed's projection: fixes the horizontal field of view; the vertical one follows from
  // the viewport's aspect ratio (xScale = cot(fovX / 2), yScale = xScale * width / height).
  // Left-handed with depth in [0, 1], as PerspectiveFovLH.
  static matrix4 ProjectionHorizontalFov(float fovX, float width, float height, float zn, float zf);
  // D3DXMatrixOrthoLH: view volume width x height centred on the z axis, depth [zn, zf] -> [0, 1].
  static matrix4 OrthoLH(float width, float height, float zn, float zf);
  // Normalized device coordinates to pixels: x in [-1, 1] -> [0, width], y in [-1, 1] ->
  // [height, 0] (y grows downward), z unchanged.
  static matrix4 Viewport(float width, float height);

  static matrix4 Transpose(const matrix4& m);
  static float Determinant(const matrix4& m);

  // Relative singularity bound for InverseGeneral: a matrix counts as singular when
  // |det| <= tolerance * (product of its row lengths), a test independent of the matrix's scale.
  static constexpr float kSingularTolerance = 1e-6f;
  // General inverse (cofactors; where the determinant would leave float's range, each row is
  // first scaled by a power of two, so huge and tiny matrices neither overflow nor underflow).
  // Empty when the matrix is singular by the bound above, or has a NaN or infinite entry; a
  // returned matrix is always finite.
  static std::optional<matrix4> InverseGeneral(const matrix4& m,
                                               float tolerance = kSingularTolerance);
  // The normal matrix of the transform m (normalMatrix::Of).
  static normalMatrix NormalMatrix(const matrix4& m);

  matrix4& operator*=(const matrix4& b);

 private:
  // The orthonormal axes of a view from loc to lookAt: rows n, o, a of the object look-at.
  struct LookAtAxes {
    point3 n, o, a;
  };
  // Forced inline: a call returning the nine floats through memory costs more than the math.
  __attribute__((always_inline)) static LookAtAxes LookAtAxesOf(const point3& loc,
                                                                const point3& lookAt,
                                                                const point3& up);
  // The degenerate cases (zero view direction, up zero or parallel to it, lengths outside
  // float's normal range), out of line.
  static LookAtAxes LookAtAxesSlow(const point3& loc, const point3& lookAt, const point3& up);
};

inline constexpr matrix4 matrix4::Identity{};

// What takes normals through a transform: the inverse transpose of its 3x3 part, translation
// cleared. A type of its own, so that a world matrix cannot be passed by mistake where normals
// need this one (TransformNormal, TransformNormals).
class normalMatrix {
 public:
  constexpr normalMatrix() = default;  // the identity's
  // The normal matrix of the transform m. When m's 3x3 part is singular, the cofactor matrix
  // scaled to unit magnitude, which still gives the limiting normal directions once normals
  // are renormalized. For a rigid m, its 3x3 part.
  static normalMatrix Of(const matrix4& m);
  // m's 3x3 part taken as the normal matrix as it is: for a matrix already inverted and
  // transposed, or a rotation, which is its own.
  static constexpr normalMatrix AsIs(const matrix4& m) { return normalMatrix(m); }
  // As a matrix4 (no translation, last column (0, 0, 0, 1)).
  constexpr const matrix4& Matrix() const { return m_; }

 private:
  explicit constexpr normalMatrix(const matrix4& m)
      : m_(m._11, m._12, m._13, 0, m._21, m._22, m._23, 0, m._31, m._32, m._33, 0, 0, 0, 0, 1) {}
  matrix4 m_;
};

inline normalMatrix matrix4::NormalMatrix(const matrix4& m) { return normalMatrix::Of(m); }

inline matrix4::LookAtAxes matrix4::LookAtAxesOf(const point3& loc, const point3& lookAt,
                                                 const point3& up) {
  constexpr float kMin = std::numeric_limits<float>::min(),
                  kMax = std::numeric_limits<float>::max();
  point3 a = lookAt - loc;
  const float a2 = a.MagSquared();
  a *= 1.0f / std::sqrt(a2);  // checked below with the rest: zero or infinite a2 gives NaN
  // |up ^ a| = |up| sin(angle). Rounding tilts up ^ a off perpendicular by about
  // 1e-7 / sin(angle), negligible above sin = 0.1; closer to the view direction (and for the
  // degenerate cases) the slow path orthogonalizes first.
  point3 n = up ^ a;
  const float n2 = n.MagSquared(), up2 = up.MagSquared();
  if (!(n2 > 0.01f * up2 && n2 >= kMin && up2 <= kMax && a2 >= kMin && a2 <= kMax))
    return LookAtAxesSlow(loc, lookAt, up);
  n *= 1.0f / std::sqrt(n2);
  return {n, a ^ n, a};
}

// Matrices read as 4x4 tables here.
// clang-format off
inline matrix4 matrix4::ObjectLookAt(const point3& loc, const point3& lookAt, const point3& up) {
  const LookAtAxes f = LookAtAxesOf(loc, lookAt, up);
  return {f.n.x, f.n.y, f.n.z, 0, f.o.x, f.o.y, f.o.z, 0,
          f.a.x, f.a.y, f.a.z, 0, loc.x, loc.y, loc.z, 1};
}

inline matrix4 matrix4::CameraLookAt(const point3& loc, const point3& lookAt, const point3& up) {
  const LookAtAxes f = LookAtAxesOf(loc, lookAt, up);
  return {f.n.x, f.o.x, f.a.x, 0, f.n.y, f.o.y, f.a.y, 0,
          f.n.z, f.o.z, f.a.z, 0, -(loc * f.n), -(loc * f.o), -(loc * f.a), 1};
}

inline matrix4 matrix4::PerspectiveFovLH(float fovY, float aspect, float zn, float zf) {
  const float yScale = 1.0f / std::tan(0.5f * fovY);
  const float xScale = yScale / aspect;
  const float q = zf / (zf - zn);
  return {xScale, 0, 0, 0, 0, yScale, 0, 0, 0, 0, q, 1, 0, 0, -q * zn, 0};
}

inline matrix4 matrix4::ProjectionHorizontalFov(float fovX, float width, float height, float zn,
                                                float zf) {
  const float xScale = 1.0f / std::tan(0.5f * fovX);
  const float yScale = xScale * (width / height);
  const float q = zf / (zf - zn);
  return {xScale, 0, 0, 0, 0, yScale, 0, 0, 0, 0, q, 1, 0, 0, -q * zn, 0};
}
// clang-format on

// out = a * b without temporaries. `out` may alias `a` or `b`.
inline void MatMult(matrix4& out, const matrix4& a, const matrix4& b) {
#if GIMBAL_MATH_SSE2
  const __m128 b0 = _mm_load_ps(&b._11), b1 = _mm_load_ps(&b._21);
  const __m128 b2 = _mm_load_ps(&b._31), b3 = _mm_load_ps(&b._41);
  const __m128 a0 = _mm_load_ps(&a._11), a1 = _mm_load_ps(&a._21);
  const __m128 a2 = _mm_load_ps(&a._31), a3 = _mm_load_ps(&a._41);
  auto row = [&](__m128 r) {
    __m128 s = _mm_mul_ps(_mm_shuffle_ps(r, r, _MM_SHUFFLE(0, 0, 0, 0)), b0);
    s = _mm_add_ps(s, _mm_mul_ps(_mm_shuffle_ps(r, r, _MM_SHUFFLE(1, 1, 1, 1)), b1));
    s = _mm_add_ps(s, _mm_mul_ps(_mm_shuffle_ps(r, r, _MM_SHUFFLE(2, 2, 2, 2)), b2));
    return _mm_add_ps(s, _mm_mul_ps(_mm_shuffle_ps(r, r, _MM_SHUFFLE(3, 3, 3, 3)), b3));
  };
  _mm_store_ps(&out._11, row(a0));
  _mm_store_ps(&out._21, row(a1));
  _mm_store_ps(&out._31, row(a2));
  _mm_store_ps(&out._41, row(a3));
#else
  const matrix4 bb = b, aa = a;  // copies make aliasing safe
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      out(i, j) =
          aa(i, 0) * bb(0, j) + aa(i, 1) * bb(1, j) + aa(i, 2) * bb(2, j) + aa(i, 3) * bb(3, j);
#endif
}

inline matrix4 operator*(const matrix4& a, const matrix4& b) {
  matrix4 out;
  MatMult(out, a, b);
  return out;
}
inline matrix4& matrix4::operator*=(const matrix4& b) {
  MatMult(*this, *this, b);
  return *this;
}

// Row vector times matrix with w = 1 and no divide (affine transforms; see TransformCoord).
inline point3 operator*(const point3& v, const matrix4& m) {
  return {v.x * m._11 + v.y * m._21 + v.z * m._31 + m._41,
          v.x * m._12 + v.y * m._22 + v.z * m._32 + m._42,
          v.x * m._13 + v.y * m._23 + v.z * m._33 + m._43};
}
// The seed's spelling `M * v` means the same as `v * M`: v is still a row vector.
inline point3 operator*(const matrix4& m, const point3& v) { return v * m; }

inline point4 operator*(const point4& v, const matrix4& m) {
  return {v.x * m._11 + v.y * m._21 + v.z * m._31 + v.w * m._41,
          v.x * m._12 + v.y * m._22 + v.z * m._32 + v.w * m._42,
          v.x * m._13 + v.y * m._23 + v.z * m._33 + v.w * m._43,
          v.x * m._14 + v.y * m._24 + v.z * m._34 + v.w * m._44};
}
inline point4 operator*(const matrix4& m, const point4& v) { return v * m; }

inline point3 TransformPoint(const point3& p, const matrix4& m) { return p * m; }
// w = 0: directions ignore the translation.
inline point3 TransformVector(const point3& v, const matrix4& m) {
  return {v.x * m._11 + v.y * m._21 + v.z * m._31, v.x * m._12 + v.y * m._22 + v.z * m._32,
          v.x * m._13 + v.y * m._23 + v.z * m._33};
}
// A normal through the transform whose normal matrix is nm, renormalized (zero stays zero).
inline point3 TransformNormal(const point3& n, const normalMatrix& nm) {
  return TransformVector(n, nm.Matrix()).Normalized();
}
// w = 1 with the divide by the resulting w (D3DXVec3TransformCoord).
inline point3 TransformCoord(const point3& p, const matrix4& m) {
  return (point4(p, 1.0f) * m).Project();
}

bool operator==(const matrix4& a, const matrix4& b);
inline bool operator!=(const matrix4& a, const matrix4& b) { return !(a == b); }
// Every entry within `tolerance` (absolute).
bool ApproxEqual(const matrix4& a, const matrix4& b, float tolerance = kEpsilon);
bool IsFinite(const matrix4& m);

std::ostream& operator<<(std::ostream& os, const matrix4& m);

}  // namespace gimbal
