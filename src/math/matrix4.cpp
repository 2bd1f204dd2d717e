// matrix4 builders, inverses and the look-at fallbacks.
#include "gimbal/math/matrix4.hpp"

#include "gimbal/core/cpu.hpp"
#include "matrix4_kernels.hpp"

#if GIMBAL_MATH_SSE2
#include "inverse_sse.hpp"
#endif

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <ostream>

namespace gimbal {

matrix4 matrix4::Translation(const point3& p) {
  matrix4 m;
  m.SetLoc(p);
  return m;
}

// Matrices read as 4x4 tables here.
// clang-format off
matrix4 matrix4::XRot(float theta) {
  const float c = std::cos(theta), s = std::sin(theta);
  return {1, 0, 0, 0, 0, c, s, 0, 0, -s, c, 0, 0, 0, 0, 1};
}

matrix4 matrix4::YRot(float theta) {
  const float c = std::cos(theta), s = std::sin(theta);
  return {c, 0, -s, 0, 0, 1, 0, 0, s, 0, c, 0, 0, 0, 0, 1};
}

matrix4 matrix4::ZRot(float theta) {
  const float c = std::cos(theta), s = std::sin(theta);
  return {c, s, 0, 0, -s, c, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
}

matrix4 matrix4::AxisAngle(const point3& axis, float theta) {
  const float len2 = axis.MagSquared();
  if (!(len2 > 0.0f)) return matrix4();
  const point3 u = axis / std::sqrt(len2);
  const float c = std::cos(theta), s = std::sin(theta), C = 1.0f - c;
  const float x = u.x, y = u.y, z = u.z;
  return {x * x * C + c,     x * y * C + z * s, x * z * C - y * s, 0,
          y * x * C - z * s, y * y * C + c,     y * z * C + x * s, 0,
          z * x * C + y * s, z * y * C - x * s, z * z * C + c,     0,
          0,                 0,                 0,                 1};
}

matrix4 matrix4::Scale(const point3& s) {
  return {s.x, 0, 0, 0, 0, s.y, 0, 0, 0, 0, s.z, 0, 0, 0, 0, 1};
}

matrix4 matrix4::YawPitchRollZXY(float yaw, float pitch, float roll) {
  return ZRot(roll) * XRot(pitch) * YRot(yaw);
}
// clang-format on

matrix4::LookAtAxes matrix4::LookAtAxesSlow(const point3& loc, const point3& lookAt,
                                            const point3& up) {
  // Normalized() rescales lengths outside float's range; a zero direction stays zero.
  point3 a = (lookAt - loc).Normalized();
  if (!(a.MagSquared() > 0.5f)) a = point3::UnitZ;  // loc == lookAt (or NaN)
  // Gram-Schmidt, then a cross product with a: rounding left along a in the orthogonalized up
  // drops out of the cross product, so the frame is orthonormal however close up is to a.
  const point3 u = up.Normalized();
  point3 n = (u - a * (u * a)) ^ a;
  // Zero up, or up within about 1e-5 radians of the view direction: +y, or +z when the view
  // direction is itself along y.
  if (!(n.MagSquared() > 1e-10f)) {
    const point3 f = std::fabs(a.y) < 0.9f ? point3::UnitY : point3::UnitZ;
    n = (f - a * (f * a)) ^ a;
  }
  n.Normalize();
  return {n, a ^ n, a};
}

// Matrices read as 4x4 tables here.
// clang-format off
matrix4 matrix4::Inverse(const matrix4& in) {
  const point3 n = in.GetN(), o = in.GetO(), a = in.GetA(), p = in.GetLoc();
  return {in._11, in._21, in._31, 0, in._12, in._22, in._32, 0,
          in._13, in._23, in._33, 0, -(p * n), -(p * o), -(p * a), 1};
}

matrix4 matrix4::OrthoLH(float width, float height, float zn, float zf) {
  const float q = 1.0f / (zf - zn);
  return {2.0f / width, 0, 0, 0, 0, 2.0f / height, 0, 0, 0, 0, q, 0, 0, 0, -zn * q, 1};
}

matrix4 matrix4::Viewport(float width, float height) {
  const float hw = 0.5f * width, hh = 0.5f * height;
  return {hw, 0, 0, 0, 0, -hh, 0, 0, 0, 0, 1, 0, hw, hh, 0, 1};
}

matrix4 matrix4::Transpose(const matrix4& m) {
  return {m._11, m._21, m._31, m._41, m._12, m._22, m._32, m._42,
          m._13, m._23, m._33, m._43, m._14, m._24, m._34, m._44};
}
// clang-format on

namespace {

// The twelve 2x2 minors of the Laplace expansion by the top two and bottom two rows.
struct Minors {
  float s0, s1, s2, s3, s4, s5, c0, c1, c2, c3, c4, c5;
  float Det() const { return s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0; }
};

Minors ComputeMinors(const float* a) {
  Minors k;
  k.s0 = a[0] * a[5] - a[4] * a[1];
  k.s1 = a[0] * a[6] - a[4] * a[2];
  k.s2 = a[0] * a[7] - a[4] * a[3];
  k.s3 = a[1] * a[6] - a[5] * a[2];
  k.s4 = a[1] * a[7] - a[5] * a[3];
  k.s5 = a[2] * a[7] - a[6] * a[3];
  k.c5 = a[10] * a[15] - a[14] * a[11];
  k.c4 = a[9] * a[15] - a[13] * a[11];
  k.c3 = a[9] * a[14] - a[13] * a[10];
  k.c2 = a[8] * a[15] - a[12] * a[11];
  k.c1 = a[8] * a[14] - a[12] * a[10];
  k.c0 = a[8] * a[13] - a[12] * a[9];
  return k;
}

// Scales each row by a power of two (exact) so that its largest entry lies in [0.5, 1), which
// keeps the products of the cofactor expansion inside float's range for any finite matrix.
// Returns false for a zero row; row r is scaled by 2^-exponents[r].
bool ScaleRows(const float* in, float* out, int* exponents) {
  for (int r = 0; r < 4; ++r) {
    float mx = 0.0f;
    for (int c = 0; c < 4; ++c) mx = std::fmax(mx, std::fabs(in[4 * r + c]));
    if (!(mx > 0.0f)) return false;
    std::frexp(mx, &exponents[r]);
    for (int c = 0; c < 4; ++c) out[4 * r + c] = std::ldexp(in[4 * r + c], -exponents[r]);
  }
  return true;
}

}  // namespace

float matrix4::Determinant(const matrix4& m) {
  if (!IsFinite(m)) return ComputeMinors(m.Data()).Det();  // inf or NaN propagates
  float a[16];
  int e[4];
  if (!ScaleRows(m.Data(), a, e)) return 0.0f;
  const double det = ComputeMinors(a).Det();
  return static_cast<float>(std::ldexp(det, e[0] + e[1] + e[2] + e[3]));
}

namespace detail {

std::optional<matrix4> InverseGeneralScalar(const matrix4& m, float tolerance) {
  if (!IsFinite(m)) return std::nullopt;
  // inverse(S M) = inverse(M) S^-1 for the diagonal row scaling S, and Hadamard's ratio below
  // does not change under row scaling, so the singularity test is unaffected.
  float a[16];
  int e[4];
  if (!ScaleRows(m.Data(), a, e)) return std::nullopt;

  const Minors c = ComputeMinors(a);
  const float det = c.Det();

  // Hadamard's bound: |det| <= product of the row lengths, with equality for orthogonal rows.
  float rows = 1.0f;
  for (int r = 0; r < 4; ++r) {
    const float* v = a + 4 * r;
    rows *= v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3];
  }
  if (!(det * det > tolerance * tolerance * rows)) return std::nullopt;

  // Matrices read as 4x4 tables here.
  // clang-format off
  const float s = 1.0f / det;
  matrix4 r(
      (a[5] * c.c5 - a[6] * c.c4 + a[7] * c.c3) * s,
      (-a[1] * c.c5 + a[2] * c.c4 - a[3] * c.c3) * s,
      (a[13] * c.s5 - a[14] * c.s4 + a[15] * c.s3) * s,
      (-a[9] * c.s5 + a[10] * c.s4 - a[11] * c.s3) * s,
      (-a[4] * c.c5 + a[6] * c.c2 - a[7] * c.c1) * s,
      (a[0] * c.c5 - a[2] * c.c2 + a[3] * c.c1) * s,
      (-a[12] * c.s5 + a[14] * c.s2 - a[15] * c.s1) * s,
      (a[8] * c.s5 - a[10] * c.s2 + a[11] * c.s1) * s,
      (a[4] * c.c4 - a[5] * c.c2 + a[7] * c.c0) * s,
      (-a[0] * c.c4 + a[1] * c.c2 - a[3] * c.c0) * s,
      (a[12] * c.s4 - a[13] * c.s2 + a[15] * c.s0) * s,
      (-a[8] * c.s4 + a[9] * c.s2 - a[11] * c.s0) * s,
      (-a[4] * c.c3 + a[5] * c.c1 - a[6] * c.c0) * s,
      (a[0] * c.c3 - a[1] * c.c1 + a[2] * c.c0) * s,
      (-a[12] * c.s3 + a[13] * c.s1 - a[14] * c.s0) * s,
      (a[8] * c.s3 - a[9] * c.s1 + a[10] * c.s0) * s);
  // clang-format on
  // Undo the row scaling: column j of the inverse is multiplied by row j's scale.
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) r(row, col) = std::ldexp(r(row, col), -e[col]);
  // Entries can still overflow when the matrix spans more than float's range.
  if (!IsFinite(r)) return std::nullopt;
  return r;
}

}  // namespace detail

std::optional<matrix4> detail::InverseGeneralSse2(const matrix4& m, float tolerance) {
#if GIMBAL_MATH_SSE2
  matrix4 r{matrix4::NoInit{}};
  if (InverseCofactorSse(m, tolerance, r) == InverseStatus::kOk) return r;
#endif
  return InverseGeneralScalar(m, tolerance);
}

namespace {

std::optional<matrix4> ResolveInverse(const matrix4& m, float tolerance);

// The path for this CPU, chosen on the first call (ResolveInverse replaces itself): a plain
// load and indirect call afterwards, and safe to use during static initialization.
std::atomic<detail::InverseFn*> gInverse{ResolveInverse};

std::optional<matrix4> ResolveInverse(const matrix4& m, float tolerance) {
  detail::InverseFn* chosen = detail::InverseGeneralSse2;
#if defined(__x86_64__)
  if (ActiveSimdLevel() >= SimdLevel::AVX2) chosen = detail::kInverseGeneralAvx2;
#endif
  gInverse.store(chosen, std::memory_order_relaxed);
  return chosen(m, tolerance);
}

}  // namespace

std::optional<matrix4> matrix4::InverseGeneral(const matrix4& m, float tolerance) {
  return gInverse.load(std::memory_order_relaxed)(m, tolerance);
}

normalMatrix normalMatrix::Of(const matrix4& m) {
  const point3 r0 = m.GetN(), r1 = m.GetO(), r2 = m.GetA();
  // Rows of the cofactor matrix; cofactor = det * inverse transpose.
  point3 c0 = r1 ^ r2, c1 = r2 ^ r0, c2 = r0 ^ r1;
  const float det = r0 * c0;
  const float bound = r0.MagSquared() * r1.MagSquared() * r2.MagSquared();
  float s;
  if (det * det > 1e-12f * bound && std::isfinite(1.0f / det)) {
    s = 1.0f / det;
  } else {
    const float mx = std::fmax(
        std::fmax(std::fmax(std::fabs(c0.x), std::fabs(c0.y)),
                  std::fmax(std::fabs(c0.z), std::fabs(c1.x))),
        std::fmax(std::fmax(std::fabs(c1.y), std::fabs(c1.z)),
                  std::fmax(std::fmax(std::fabs(c2.x), std::fabs(c2.y)), std::fabs(c2.z))));
    s = mx > 0.0f ? (det < 0.0f ? -1.0f : 1.0f) / mx : 0.0f;
  }
  c0 *= s;
  c1 *= s;
  c2 *= s;
  return normalMatrix({c0.x, c0.y, c0.z, 0, c1.x, c1.y, c1.z, 0, c2.x, c2.y, c2.z, 0, 0, 0, 0, 1});
}

bool operator==(const matrix4& a, const matrix4& b) {
  for (int i = 0; i < 16; ++i)
    if (a.Data()[i] != b.Data()[i]) return false;
  return true;
}

bool ApproxEqual(const matrix4& a, const matrix4& b, float tolerance) {
  for (int i = 0; i < 16; ++i)
    if (!ApproxEqual(a.Data()[i], b.Data()[i], tolerance)) return false;
  return true;
}

bool IsFinite(const matrix4& m) {
  for (int i = 0; i < 16; ++i)
    if (!std::isfinite(m.Data()[i])) return false;
  return true;
}

std::ostream& operator<<(std::ostream& os, const matrix4& m) {
  for (int r = 0; r < 4; ++r) {
    os << (r == 0 ? "[" : " ");
    for (int c = 0; c < 4; ++c) os << (c ? " " : "") << m(r, c);
    os << (r == 3 ? "]" : "\n");
  }
  return os;
}

}  // namespace gimbal
