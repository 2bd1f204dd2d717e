// matrix4: closed forms (REFERENCE.md), GLM as oracle, double-precision references, random
// properties and the documented behaviour on degenerate input.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <utility>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtx/euler_angles.hpp>

#include "gimbal/math/batch.hpp"
#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::FromGlm;
using test::MaxRelError;
using test::Rng;
using test::ToGlm;

// ---------------------------------------------------------------------------------------------
// Double-precision reference (row-major, same layout as matrix4).
using Mat4d = std::array<double, 16>;

Mat4d ToD(const matrix4& m) {
  Mat4d d{};
  for (int i = 0; i < 16; ++i) d[static_cast<size_t>(i)] = m.Data()[i];
  return d;
}

double& At(Mat4d& m, int r, int c) { return m[static_cast<size_t>(r * 4 + c)]; }
double At(const Mat4d& m, int r, int c) { return m[static_cast<size_t>(r * 4 + c)]; }

// Gauss-Jordan with partial pivoting; nullopt on an exactly zero pivot.
std::optional<Mat4d> InverseD(const Mat4d& in) {
  double a[4][8];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 8; ++c) a[r][c] = c < 4 ? At(in, r, c) : (c - 4 == r ? 1.0 : 0.0);
  for (int c = 0; c < 4; ++c) {
    int p = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::fabs(a[r][c]) > std::fabs(a[p][c])) p = r;
    if (a[p][c] == 0.0) return std::nullopt;
    if (p != c)
      for (int k = 0; k < 8; ++k) std::swap(a[p][k], a[c][k]);
    const double piv = a[c][c];
    for (int k = 0; k < 8; ++k) a[c][k] /= piv;
    for (int r = 0; r < 4; ++r) {
      if (r == c) continue;
      const double f = a[r][c];
      for (int k = 0; k < 8; ++k) a[r][k] -= f * a[c][k];
    }
  }
  Mat4d out{};
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) At(out, r, c) = a[r][c + 4];
  return out;
}

// Gaussian elimination with partial pivoting.
double DeterminantD(Mat4d m) {
  double det = 1.0;
  for (int c = 0; c < 4; ++c) {
    int p = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::fabs(At(m, r, c)) > std::fabs(At(m, p, c))) p = r;
    if (At(m, p, c) == 0.0) return 0.0;
    if (p != c) {
      for (int k = 0; k < 4; ++k) std::swap(At(m, p, k), At(m, c, k));
      det = -det;
    }
    det *= At(m, c, c);
    for (int r = c + 1; r < 4; ++r) {
      const double f = At(m, r, c) / At(m, c, c);
      for (int k = c; k < 4; ++k) At(m, r, k) -= f * At(m, c, k);
    }
  }
  return det;
}

double NormInfD(const Mat4d& m) {
  double n = 0.0;
  for (int r = 0; r < 4; ++r) {
    double s = 0.0;
    for (int c = 0; c < 4; ++c) s += std::fabs(At(m, r, c));
    n = std::fmax(n, s);
  }
  return n;
}

double MaxAbsD(const Mat4d& m) {
  double n = 0.0;
  for (double v : m) n = std::fmax(n, std::fabs(v));
  return n;
}

// Product of the row lengths (Hadamard's bound on |det|).
double HadamardD(const Mat4d& m) {
  double p = 1.0;
  for (int r = 0; r < 4; ++r) {
    double s = 0.0;
    for (int c = 0; c < 4; ++c) s += At(m, r, c) * At(m, r, c);
    p *= std::sqrt(s);
  }
  return p;
}

double CondD(const matrix4& m) {
  const auto inv = InverseD(ToD(m));
  return inv ? NormInfD(ToD(m)) * NormInfD(*inv) : std::numeric_limits<double>::infinity();
}

// max |a - e| / max |e|: normwise relative error.
double NormwiseError(const matrix4& a, const Mat4d& e) {
  double d = 0.0;
  for (int i = 0; i < 16; ++i)
    d = std::fmax(d, std::fabs(static_cast<double>(a.Data()[i]) - e[static_cast<size_t>(i)]));
  return d / MaxAbsD(e);
}

// Each entry's error relative to the largest exact entry of its row: stays meaningful when
// rows differ in scale by many orders of magnitude.
double RowwiseError(const matrix4& a, const Mat4d& e) {
  double worst = 0.0;
  for (int r = 0; r < 4; ++r) {
    double rowMax = 0.0;
    for (int c = 0; c < 4; ++c) rowMax = std::fmax(rowMax, std::fabs(At(e, r, c)));
    for (int c = 0; c < 4; ++c)
      worst = std::fmax(worst, std::fabs(static_cast<double>(a(r, c)) - At(e, r, c)) / rowMax);
  }
  return worst;
}

// ---------------------------------------------------------------------------------------------
// Random inputs.
matrix4 RandomMatrix(Rng& rng) {
  matrix4 m;
  for (int i = 0; i < 16; ++i) m.Data()[i] = rng.Uniform(-1.0f, 1.0f);
  return m;
}

matrix4 WellConditioned(Rng& rng, double maxCond = 50.0) {
  for (;;) {
    const matrix4 m = RandomMatrix(rng);
    if (CondD(m) < maxCond) return m;
  }
}

// Non-uniform scale, rotation, translation.
matrix4 RandomAffine(Rng& rng) {
  const point3 s(rng.Uniform(0.2f, 5.0f), rng.Uniform(0.2f, 5.0f), rng.Uniform(0.2f, 5.0f));
  return matrix4::Scale(s) * rng.Rotation().ToMatrix() * matrix4::Translation(rng.Point());
}

// Largest deviation of rows 1..3 (3x3 part) from an orthonormal set.
float OrthoError(const matrix4& m) {
  const point3 r[3] = {m.GetN(), m.GetO(), m.GetA()};
  float e = 0.0f;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) e = std::fmax(e, std::fabs(r[i] * r[j] - (i == j ? 1.0f : 0.0f)));
  return e;
}

float MaxAbsDiff(const matrix4& a, const matrix4& b) {
  float e = 0.0f;
  for (int i = 0; i < 16; ++i) e = std::fmax(e, std::fabs(a.Data()[i] - b.Data()[i]));
  return e;
}

void ExpectRows(const matrix4& m, const point4 (&rows)[4], float tol) {
  for (int r = 0; r < 4; ++r)
    EXPECT_TRUE(ApproxEqual(m.Row(r), rows[r], tol)) << "row " << r << "\n" << m;
}

float Cosf(double t) { return static_cast<float>(std::cos(t)); }
float Sinf(double t) { return static_cast<float>(std::sin(t)); }

const float kAngles[] = {0.0f, 0.3f, -1.1f, kHalfPi, 2.5f, kPi, -2.9f, 4.0f};

// ---------------------------------------------------------------------------------------------
// Closed forms from REFERENCE.md.

TEST(Matrix4ClosedForm, DefaultIsIdentity) {
  const matrix4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(m(r, c), r == c ? 1.0f : 0.0f);
  EXPECT_EQ(m, matrix4::Identity);
  // Constructor arguments are read row by row.
  const matrix4 n(1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16);
  EXPECT_EQ(n._12, 2.0f);
  EXPECT_EQ(n._21, 5.0f);
  EXPECT_EQ(n._43, 15.0f);
  EXPECT_EQ(n(2, 3), 12.0f);
  EXPECT_EQ(n.Row(1), point4(5, 6, 7, 8));
  EXPECT_EQ(n.GetN(), point3(1, 2, 3));
  EXPECT_EQ(n.GetO(), point3(5, 6, 7));
  EXPECT_EQ(n.GetA(), point3(9, 10, 11));
  EXPECT_EQ(n.GetLoc(), point3(13, 14, 15));
}

TEST(Matrix4ClosedForm, XYZRotRows) {
  for (float t : kAngles) {
    const float c = Cosf(t), s = Sinf(t);
    ExpectRows(matrix4::XRot(t), {{1, 0, 0, 0}, {0, c, s, 0}, {0, -s, c, 0}, {0, 0, 0, 1}}, 1e-6f);
    ExpectRows(matrix4::YRot(t), {{c, 0, -s, 0}, {0, 1, 0, 0}, {s, 0, c, 0}, {0, 0, 0, 1}}, 1e-6f);
    ExpectRows(matrix4::ZRot(t), {{c, s, 0, 0}, {-s, c, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}, 1e-6f);
  }
  // Left-handed quarter turns: y -> z about x, z -> x about y, x -> y about z.
  EXPECT_TRUE(ApproxEqual(point3::UnitY * matrix4::XRot(kHalfPi), point3::UnitZ, 1e-6f));
  EXPECT_TRUE(ApproxEqual(point3::UnitZ * matrix4::YRot(kHalfPi), point3::UnitX, 1e-6f));
  EXPECT_TRUE(ApproxEqual(point3::UnitX * matrix4::ZRot(kHalfPi), point3::UnitY, 1e-6f));
}

TEST(Matrix4ClosedForm, AxisAngleRows) {
  Rng rng(201);
  for (int i = 0; i < 300; ++i) {
    const point3 raw = rng.Point(3.0f);
    if (raw.MagSquared() < 1e-2f) continue;
    const double t = rng.Angle() * 2.0f;
    const double len =
        std::sqrt(static_cast<double>(raw.x) * raw.x + static_cast<double>(raw.y) * raw.y +
                  static_cast<double>(raw.z) * raw.z);
    const double x = raw.x / len, y = raw.y / len, z = raw.z / len;
    const double c = std::cos(t), s = std::sin(t), C = 1.0 - c;
    auto f = [](double v) { return static_cast<float>(v); };
    const point4 rows[4] = {{f(x * x * C + c), f(x * y * C + z * s), f(x * z * C - y * s), 0},
                            {f(y * x * C - z * s), f(y * y * C + c), f(y * z * C + x * s), 0},
                            {f(z * x * C + y * s), f(z * y * C - x * s), f(z * z * C + c), 0},
                            {0, 0, 0, 1}};
    // The axis is normalized internally: raw length must not matter.
    ExpectRows(matrix4::AxisAngle(raw, static_cast<float>(t)), rows, 2e-6f);
  }
  for (float t : kAngles) {
    EXPECT_LT(MaxAbsDiff(matrix4::AxisAngle(point3::UnitX, t), matrix4::XRot(t)), 1e-6f);
    EXPECT_LT(MaxAbsDiff(matrix4::AxisAngle(point3::UnitY, t), matrix4::YRot(t)), 1e-6f);
    EXPECT_LT(MaxAbsDiff(matrix4::AxisAngle(point3::UnitZ, t), matrix4::ZRot(t)), 1e-6f);
  }
}

TEST(Matrix4ClosedForm, TranslationAndScale) {
  const point3 p(3.0f, -4.0f, 5.5f);
  ExpectRows(matrix4::Translation(p), {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {3, -4, 5.5f, 1}},
             0.0f);
  const point3 v(1.0f, 2.0f, 3.0f);
  EXPECT_EQ(v * matrix4::Translation(p), v + p);
  EXPECT_EQ(TransformVector(v, matrix4::Translation(p)), v);  // directions ignore translation
  ExpectRows(matrix4::Scale(point3(2, 3, 4)),
             {{2, 0, 0, 0}, {0, 3, 0, 0}, {0, 0, 4, 0}, {0, 0, 0, 1}}, 0.0f);
  EXPECT_EQ(matrix4::Scale(2.5f), matrix4::Scale(point3(2.5f, 2.5f, 2.5f)));
  EXPECT_EQ(v * matrix4::Scale(point3(2, 3, 4)), point3(2, 6, 12));
}

TEST(Matrix4ClosedForm, PerspectiveFovLH) {
  const float fovY = 1.1f, aspect = 16.0f / 9.0f, zn = 0.5f, zf = 200.0f;
  const matrix4 m = matrix4::PerspectiveFovLH(fovY, aspect, zn, zf);
  const float ys = static_cast<float>(1.0 / std::tan(0.5 * fovY)), xs = ys / aspect;
  const float q = zf / (zf - zn);
  ExpectRows(m, {{xs, 0, 0, 0}, {0, ys, 0, 0}, {0, 0, q, 1}, {0, 0, -zn * q, 0}}, 1e-5f);
  // Depth: zn -> 0, zf -> 1, increasing in between; w' = z.
  EXPECT_NEAR(TransformCoord(point3(0.3f, -0.2f, zn), m).z, 0.0f, 1e-6f);
  EXPECT_NEAR(TransformCoord(point3(-3.0f, 7.0f, zf), m).z, 1.0f, 1e-6f);
  float prev = -1.0f;
  for (float z = zn; z <= zf; z *= 1.7f) {
    const float d = TransformCoord(point3(0, 0, z), m).z;
    EXPECT_GT(d, prev);
    prev = d;
  }
  const point4 clip = point4(1.0f, 2.0f, 37.0f, 1.0f) * m;
  EXPECT_FLOAT_EQ(clip.w, 37.0f);
  // Frustum edges land on the NDC border.
  const float z = 10.0f, th = static_cast<float>(std::tan(0.5 * fovY));
  EXPECT_NEAR(TransformCoord(point3(0, z * th, z), m).y, 1.0f, 1e-5f);
  EXPECT_NEAR(TransformCoord(point3(z * th * aspect, 0, z), m).x, 1.0f, 1e-5f);
  EXPECT_NEAR(TransformCoord(point3(-z * th * aspect, -z * th, z), m).x, -1.0f, 1e-5f);
}

TEST(Matrix4ClosedForm, ProjectionHorizontalFovEqualsPerspectiveWithDerivedFovY) {
  const float dims[][2] = {{640, 480}, {1920, 1080}, {480, 800}, {100, 100}};
  for (const auto& d : dims) {
    const float W = d[0], H = d[1];
    for (float fovX : {0.5f, 1.2f, 1.5707964f, 2.6f}) {
      const float zn = 0.1f, zf = 1000.0f;
      const matrix4 h = matrix4::ProjectionHorizontalFov(fovX, W, H, zn, zf);
      const float fovY = static_cast<float>(2.0 * std::atan(std::tan(0.5 * fovX) * H / W));
      const matrix4 p = matrix4::PerspectiveFovLH(fovY, W / H, zn, zf);
      EXPECT_LT(MaxRelError(h, p), 2e-6f) << W << "x" << H << " fovX " << fovX;
      // The horizontal edge maps to x = 1 (the fov really is horizontal).
      const float z = 5.0f;
      EXPECT_NEAR(TransformCoord(point3(z * static_cast<float>(std::tan(0.5 * fovX)), 0, z), h).x,
                  1.0f, 2e-6f);
    }
  }
}

TEST(Matrix4ClosedForm, OrthoLH) {
  const float w = 8.0f, h = 6.0f, zn = 1.0f, zf = 21.0f;
  const matrix4 m = matrix4::OrthoLH(w, h, zn, zf);
  // D3DXMatrixOrthoLH.
  ExpectRows(
      m, {{2 / w, 0, 0, 0}, {0, 2 / h, 0, 0}, {0, 0, 1 / (zf - zn), 0}, {0, 0, zn / (zn - zf), 1}},
      1e-7f);
  EXPECT_TRUE(ApproxEqual(TransformCoord(point3(w / 2, h / 2, zn), m), point3(1, 1, 0), 1e-6f));
  EXPECT_TRUE(ApproxEqual(TransformCoord(point3(-w / 2, -h / 2, zf), m), point3(-1, -1, 1), 1e-6f));
  EXPECT_TRUE(ApproxEqual(TransformCoord(point3(0, 0, 11), m), point3(0, 0, 0.5f), 1e-6f));
  EXPECT_EQ((point4(1, 2, 3, 1) * m).w, 1.0f);  // no perspective
}

TEST(Matrix4ClosedForm, ViewportMapping) {
  const float W = 800.0f, H = 600.0f;
  const matrix4 v = matrix4::Viewport(W, H);
  EXPECT_TRUE(ApproxEqual(point3(-1, 1, 0) * v, point3(0, 0, 0), 1e-4f));  // top left
  EXPECT_TRUE(ApproxEqual(point3(1, -1, 1) * v, point3(W, H, 1), 1e-4f));  // bottom right
  Rng rng(202);
  for (int i = 0; i < 200; ++i) {
    const point3 ndc(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(0, 1));
    const point3 s = ndc * v;
    EXPECT_NEAR(s.x, (ndc.x + 1.0f) * W / 2.0f, 1e-3f);
    EXPECT_NEAR(s.y, (1.0f - ndc.y) * H / 2.0f, 1e-3f);
    EXPECT_NEAR(s.z, ndc.z, 1e-7f);
  }
}

// ---------------------------------------------------------------------------------------------
// GLM as the oracle.

TEST(Matrix4VsGlm, CameraLookAtEqualsLookAtLH) {
  Rng rng(301);
  int checked = 0;
  for (int i = 0; i < 500; ++i) {
    const point3 eye = rng.Point(), target = rng.Point(), up = rng.Point(2.0f);
    const point3 dir = target - eye;
    if (dir.Mag() < 0.5f || up.Mag() < 0.2f) continue;
    if ((dir.Normalized() ^ up.Normalized()).Mag() < 0.1f) continue;  // well away from parallel
    const matrix4 g = FromGlm(glm::lookAtLH(ToGlm(eye), ToGlm(target), ToGlm(up)));
    EXPECT_LT(MaxRelError(matrix4::CameraLookAt(eye, target, up), g), 1e-5f) << i;
    ++checked;
  }
  EXPECT_GT(checked, 300);
}

TEST(Matrix4VsGlm, PerspectiveFovLHEqualsPerspectiveLH_ZO) {
  Rng rng(302);
  for (int i = 0; i < 300; ++i) {
    const float fov = rng.Uniform(0.2f, 2.8f), aspect = rng.Uniform(0.5f, 3.0f);
    const float zn = rng.Uniform(0.01f, 10.0f), zf = zn + rng.Uniform(1.0f, 1000.0f);
    const matrix4 g = FromGlm(glm::perspectiveLH_ZO(fov, aspect, zn, zf));
    EXPECT_LT(MaxRelError(matrix4::PerspectiveFovLH(fov, aspect, zn, zf), g), 2e-6f) << i;
  }
}

TEST(Matrix4VsGlm, AxisAngleEqualsRotate) {
  Rng rng(303);
  for (int i = 0; i < 500; ++i) {
    const point3 axis = rng.Point(5.0f);
    if (axis.Mag() < 0.1f) continue;
    const float t = rng.Angle() * 2.0f;
    const matrix4 g = FromGlm(glm::rotate(glm::mat4(1.0f), t, ToGlm(axis)));
    EXPECT_LT(MaxAbsDiff(matrix4::AxisAngle(axis, t), g), 2e-6f) << i;
  }
}

TEST(Matrix4VsGlm, InverseGeneralEqualsGlmInverse) {
  Rng rng(304);
  for (int i = 0; i < 500; ++i) {
    const matrix4 m = i % 2 ? WellConditioned(rng) : RandomAffine(rng);
    const auto inv = matrix4::InverseGeneral(m);
    ASSERT_TRUE(inv.has_value()) << m;
    const matrix4 g = FromGlm(glm::inverse(ToGlm(m)));
    EXPECT_LT(NormwiseError(*inv, ToD(g)), 2e-5) << i << "\n" << m;
  }
}

TEST(Matrix4VsGlm, ProductOrder) {
  Rng rng(305);
  for (int i = 0; i < 500; ++i) {
    const matrix4 a = i % 2 ? RandomMatrix(rng) : RandomAffine(rng);
    const matrix4 b = i % 3 ? RandomMatrix(rng) : rng.Rigid();
    // Row-vector a * b is the column-vector B * A.
    const matrix4 g = FromGlm(ToGlm(b) * ToGlm(a));
    EXPECT_LT(MaxRelError(a * b, g), 1e-6f) << i;
    matrix4 out;
    MatMult(out, a, b);
    EXPECT_EQ(out, a * b);
    // The other order is a different matrix (the test can tell them apart).
    if (i % 2) {
      EXPECT_GT(MaxRelError(b * a, g), 1e-3f) << i;
    }
  }
  // Concatenation reads left to right: translate then rotate.
  const matrix4 tr = matrix4::Translation(point3(1, 0, 0)) * matrix4::ZRot(kHalfPi);
  EXPECT_TRUE(ApproxEqual(point3(0, 0, 0) * tr, point3(0, 1, 0), 1e-6f));
}

TEST(Matrix4VsGlm, YawPitchRollZXYEqualsYawPitchRoll) {
  Rng rng(306);
  for (int i = 0; i < 500; ++i) {
    const float yaw = rng.Angle(), pitch = rng.Angle(), roll = rng.Angle();
    const matrix4 g = FromGlm(glm::yawPitchRoll(yaw, pitch, roll));
    EXPECT_LT(MaxAbsDiff(matrix4::YawPitchRollZXY(yaw, pitch, roll), g), 2e-6f) << i;
  }
  // Roll is applied first, then pitch, then yaw.
  const float yaw = 0.4f, pitch = -0.7f, roll = 1.3f;
  const matrix4 expected = matrix4::AxisAngle(point3::UnitZ, roll) *
                           matrix4::AxisAngle(point3::UnitX, pitch) *
                           matrix4::AxisAngle(point3::UnitY, yaw);
  EXPECT_LT(MaxAbsDiff(matrix4::YawPitchRollZXY(yaw, pitch, roll), expected), 2e-6f);
}

TEST(Matrix4VsGlm, TransposeAndDeterminant) {
  Rng rng(307);
  for (int i = 0; i < 500; ++i) {
    const matrix4 m = i % 2 ? RandomMatrix(rng) : RandomAffine(rng);
    EXPECT_EQ(matrix4::Transpose(m), FromGlm(glm::transpose(ToGlm(m))));
    const double scale = HadamardD(ToD(m));
    EXPECT_NEAR(matrix4::Determinant(m), glm::determinant(ToGlm(m)), 1e-6 * scale) << i;
    EXPECT_EQ(matrix4::Transpose(matrix4::Transpose(m)), m);
  }
}

TEST(Matrix4VsGlm, PointTransformsMatchGlm) {
  Rng rng(308);
  for (int i = 0; i < 300; ++i) {
    const matrix4 m = RandomMatrix(rng);
    const point3 v = rng.Point();
    const glm::vec4 g = ToGlm(m) * glm::vec4(ToGlm(v), 1.0f);
    const glm::vec4 gv = ToGlm(m) * glm::vec4(ToGlm(v), 0.0f);
    EXPECT_TRUE(ApproxEqual(v * m, point3(g.x, g.y, g.z), 1e-5f));
    EXPECT_TRUE(ApproxEqual(TransformVector(v, m), point3(gv.x, gv.y, gv.z), 1e-5f));
    EXPECT_TRUE(ApproxEqual(point4(v, 1.0f) * m, point4(g.x, g.y, g.z, g.w), 1e-5f));
    if (std::fabs(g.w) > 0.1f) {
      EXPECT_TRUE(ApproxEqual(TransformCoord(v, m), point3(g.x, g.y, g.z) / g.w,
                              1e-4f * (1.0f + point3(g.x, g.y, g.z).Mag() / std::fabs(g.w))));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Double-precision references.

TEST(Matrix4VsDouble, InverseGeneralRelativeError) {
  Rng rng(401);
  double worst = 0.0;
  for (int i = 0; i < 1000; ++i) {
    const matrix4 m = i % 2 ? WellConditioned(rng) : RandomAffine(rng);
    const auto exact = InverseD(ToD(m));
    ASSERT_TRUE(exact.has_value());
    const auto inv = matrix4::InverseGeneral(m);
    ASSERT_TRUE(inv.has_value()) << m;
    // Forward error of a stable inverse: a small multiple of cond * eps.
    const double cond = NormInfD(ToD(m)) * NormInfD(*exact);
    const double err = NormwiseError(*inv, *exact);
    EXPECT_LT(err, 16.0 * cond * 6e-8) << i << " cond " << cond << "\n" << m;
    worst = std::fmax(worst, err / cond);
  }
  RecordProperty("worst_err_over_cond", std::to_string(worst));
}

// Unfiltered random matrices, condition numbers up to ~1e5: a backward-stable inverse keeps the
// residual near u * cond (cofactors and GLM stay below 2u * cond, u = 6e-8); allow 16u.
TEST(Matrix4VsDouble, ResidualScalesWithCondition) {
  Rng rng(403);
  int checked = 0;
  for (int i = 0; i < 5000; ++i) {
    const matrix4 m = RandomMatrix(rng);
    const double cond = CondD(m);
    if (cond > 1e5) continue;
    const auto inv = matrix4::InverseGeneral(m);
    if (!inv) continue;  // may count as singular near the bound
    ++checked;
    const double res = MaxAbsDiff(m * *inv, matrix4::Identity);
    EXPECT_LT(res, 1e-6 * cond + 1e-6) << i << " cond " << cond << "\n"
                                       << m << "\ninverse\n"
                                       << *inv;
  }
  EXPECT_GT(checked, 4500);
}

TEST(Matrix4VsDouble, DeterminantRelativeError) {
  Rng rng(402);
  for (int i = 0; i < 1000; ++i) {
    const matrix4 m = i % 2 ? WellConditioned(rng) : RandomAffine(rng);
    const double exact = DeterminantD(ToD(m));
    const double d = matrix4::Determinant(m);
    // Well-conditioned: |det| is within a modest factor of Hadamard's bound, so a relative
    // bound on the determinant itself is meaningful.
    EXPECT_LT(std::fabs(d - exact), 1e-5 * std::fabs(exact)) << i << "\n" << m;
  }
  EXPECT_FLOAT_EQ(matrix4::Determinant(matrix4::Scale(point3(2, 3, 4))), 24.0f);
  EXPECT_FLOAT_EQ(matrix4::Determinant(matrix4::Scale(point3(-2, 3, 4))), -24.0f);
  EXPECT_EQ(matrix4::Determinant(matrix4(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)), 0.0f);
}

// ---------------------------------------------------------------------------------------------
// Seeded random properties.

TEST(Matrix4Props, TimesInverseIsIdentity) {
  Rng rng(501);
  for (int i = 0; i < 1000; ++i) {
    const matrix4 m = i % 2 ? WellConditioned(rng) : RandomAffine(rng);
    const auto inv = matrix4::InverseGeneral(m);
    ASSERT_TRUE(inv.has_value());
    EXPECT_LT(MaxAbsDiff(m * *inv, matrix4::Identity), 5e-5f) << i << "\n" << m;
    EXPECT_LT(MaxAbsDiff(*inv * m, matrix4::Identity), 5e-5f) << i << "\n" << m;
  }
}

TEST(Matrix4Props, RigidInverseMatchesGeneralOnlyOnRigid) {
  Rng rng(502);
  for (int i = 0; i < 500; ++i) {
    const matrix4 r = rng.Rigid();
    const auto g = matrix4::InverseGeneral(r);
    ASSERT_TRUE(g.has_value());
    EXPECT_LT(MaxRelError(matrix4::Inverse(r), *g), 1e-5f) << i;
    EXPECT_LT(MaxAbsDiff(r * matrix4::Inverse(r), matrix4::Identity), 1e-5f);

    // With scale the transpose trick is wrong; the general inverse is still right.
    const matrix4 s = matrix4::Scale(rng.Uniform(1.5f, 4.0f)) * r;
    const auto gs = matrix4::InverseGeneral(s);
    ASSERT_TRUE(gs.has_value());
    EXPECT_LT(MaxAbsDiff(s * *gs, matrix4::Identity), 1e-4f);
    EXPECT_GT(MaxAbsDiff(s * matrix4::Inverse(s), matrix4::Identity), 1.0f);
    EXPECT_GT(MaxRelError(matrix4::Inverse(s), *gs), 0.5f);
  }
}

TEST(Matrix4Props, ObjectLookAtFrame) {
  Rng rng(503);
  for (int i = 0; i < 1000; ++i) {
    const point3 loc = rng.Point(), target = rng.Point(), up = rng.Point(2.0f);
    const point3 dir = target - loc;
    if (dir.Mag() < 0.5f || up.Mag() < 0.2f) continue;
    if ((dir.Normalized() ^ up.Normalized()).Mag() < 0.1f) continue;
    const matrix4 m = matrix4::ObjectLookAt(loc, target, up);
    // Object +z (a direction) looks at the target; row 4 is the location.
    EXPECT_TRUE(ApproxEqual(TransformVector(point3::UnitZ, m), dir.Normalized(), 2e-6f));
    EXPECT_EQ(m.GetLoc(), loc);
    EXPECT_EQ(m.Row(3).w, 1.0f);
    EXPECT_EQ(m._14, 0.0f);
    EXPECT_EQ(m._24, 0.0f);
    EXPECT_EQ(m._34, 0.0f);
    EXPECT_LT(OrthoError(m), 2e-6f);
    EXPECT_NEAR(matrix4::Determinant(m), 1.0f, 1e-5f);  // a rotation, not a reflection
    // o lies in the plane of up and the view direction, on up's side; n is perpendicular to up.
    EXPECT_GT(m.GetO() * up, 0.0f);
    EXPECT_NEAR(m.GetN() * up.Normalized(), 0.0f, 2e-6f);
    // The target is straight ahead.
    EXPECT_TRUE(ApproxEqual(loc + m.GetA() * dir.Mag(), target, 1e-4f));
  }
}

TEST(Matrix4Props, CameraLookAtPutsTargetOnZAxis) {
  Rng rng(504);
  for (int i = 0; i < 1000; ++i) {
    const point3 loc = rng.Point(), target = rng.Point(), up = rng.Point(2.0f);
    const point3 dir = target - loc;
    if (dir.Mag() < 0.5f || up.Mag() < 0.2f) continue;
    if ((dir.Normalized() ^ up.Normalized()).Mag() < 0.1f) continue;
    const matrix4 v = matrix4::CameraLookAt(loc, target, up);
    const point3 t = target * v;
    // Rounding grows with the coordinates' magnitude (glm::lookAtLH stays within 2e-7 of it).
    const float tol = 4e-6f * (1.0f + loc.Mag() + target.Mag());
    EXPECT_NEAR(t.x, 0.0f, tol);
    EXPECT_NEAR(t.y, 0.0f, tol);
    EXPECT_NEAR(t.z, dir.Mag(), tol);
    EXPECT_TRUE(ApproxEqual(loc * v, point3::Zero, tol));
    // Up points up on screen: its view-space y is positive, x is zero.
    const point3 u = TransformVector(up, v);
    EXPECT_GT(u.y, 0.0f);
    EXPECT_NEAR(u.x, 0.0f, 1e-5f);
  }
}

TEST(Matrix4Props, CameraLookAtIsInverseOfObjectLookAt) {
  Rng rng(505);
  for (int i = 0; i < 1000; ++i) {
    const point3 loc = rng.Point(), target = rng.Point(), up = rng.Point(2.0f);
    if ((target - loc).Mag() < 0.5f || up.Mag() < 0.2f) continue;
    const matrix4 o = matrix4::ObjectLookAt(loc, target, up);
    const matrix4 c = matrix4::CameraLookAt(loc, target, up);
    EXPECT_LT(MaxRelError(c, matrix4::Inverse(o)), 1e-6f) << i;
    const auto g = matrix4::InverseGeneral(o);
    ASSERT_TRUE(g.has_value());
    EXPECT_LT(MaxRelError(c, *g), 2e-5f) << i;
    EXPECT_LT(MaxAbsDiff(o * c, matrix4::Identity), 2e-5f) << i;
  }
}

TEST(Matrix4Props, NormalMatrixKeepsNormalsPerpendicular) {
  Rng rng(506);
  int naiveBroken = 0;
  for (int i = 0; i < 1000; ++i) {
    const matrix4 m = RandomAffine(rng);
    const normalMatrix normals = matrix4::NormalMatrix(m);
    const matrix4& nm = normals.Matrix();
    const point3 n = rng.UnitVector();
    point3 t = (n ^ rng.UnitVector());
    if (t.Mag() < 0.1f) continue;
    t.Normalize();
    const point3 tt = TransformVector(t, m).Normalized();
    const point3 nn = TransformNormal(n, normals);
    EXPECT_NEAR(nn.Mag(), 1.0f, 1e-5f);
    EXPECT_NEAR(nn * tt, 0.0f, 2e-5f) << i;
    // Transforming the normal by m itself generally breaks perpendicularity.
    if (std::fabs(TransformVector(n, m).Normalized() * tt) > 1e-2f) ++naiveBroken;
    // Oracle: the inverse transpose of the 3x3 part, in double; translation cleared.
    const auto inv = InverseD(ToD(m));
    ASSERT_TRUE(inv.has_value());
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(nm(r, c), At(*inv, c, r), 1e-5 * MaxAbsD(*inv)) << i << " " << r << c;
    EXPECT_EQ(nm.Row(3), point4(0, 0, 0, 1));
    EXPECT_EQ(nm._14, 0.0f);
    EXPECT_EQ(nm._24, 0.0f);
    EXPECT_EQ(nm._34, 0.0f);
  }
  EXPECT_GT(naiveBroken, 500);
  // Rigid: the normal matrix is the rotation itself.
  for (int i = 0; i < 200; ++i) {
    const matrix4 r = rng.Rigid();
    matrix4 rot = r;
    rot.SetLoc(point3::Zero);
    EXPECT_LT(MaxAbsDiff(matrix4::NormalMatrix(r).Matrix(), rot), 2e-6f);
  }
}

template <class M>
concept TransformsNormals = requires(point3 n, std::span<const point3> in, std::span<point3> out,
                                     M m) {
  TransformNormal(n, m);
  TransformNormals(in, out, m);
};

// Normals go through a normalMatrix only: a world matrix cannot stand in for one by mistake,
// and taking a matrix as one as it is says so.
TEST(Matrix4Props, NormalsTakeANormalMatrixNotATransform) {
  static_assert(TransformsNormals<normalMatrix>);
  static_assert(!TransformsNormals<matrix4>);
  static_assert(!std::is_convertible_v<matrix4, normalMatrix>);
  static_assert(!std::is_constructible_v<normalMatrix, matrix4>);
  // AsIs keeps the 3x3 part and clears the rest; Of inverts and transposes it.
  const matrix4 m = matrix4::Scale(point3(2, 4, 8)) * matrix4::Translation(point3(1, 2, 3));
  const matrix4 a = normalMatrix::AsIs(m).Matrix();
  EXPECT_EQ(a, matrix4::Scale(point3(2, 4, 8)));
  EXPECT_EQ(normalMatrix::Of(m).Matrix(), matrix4::Scale(point3(0.5f, 0.25f, 0.125f)));
  EXPECT_EQ(normalMatrix().Matrix(), matrix4::Identity);
}

TEST(Matrix4Props, MemberBuildersMatchFactories) {
  Rng rng(507);
  for (int i = 0; i < 100; ++i) {
    const point3 p = rng.Point(), q = rng.Point(), u = rng.Point();
    const float t = rng.Angle();
    matrix4 m = RandomMatrix(rng);  // every builder must overwrite all 16 entries
    m.ToIdentity();
    EXPECT_EQ(m, matrix4::Identity);
    m = RandomMatrix(rng);
    m.ToTranslation(p);
    EXPECT_EQ(m, matrix4::Translation(p));
    m = RandomMatrix(rng);
    m.ToXRot(t);
    EXPECT_EQ(m, matrix4::XRot(t));
    m = RandomMatrix(rng);
    m.ToYRot(t);
    EXPECT_EQ(m, matrix4::YRot(t));
    m = RandomMatrix(rng);
    m.ToZRot(t);
    EXPECT_EQ(m, matrix4::ZRot(t));
    m = RandomMatrix(rng);
    m.ToAxisAngle(u, t);
    EXPECT_EQ(m, matrix4::AxisAngle(u, t));
    m = RandomMatrix(rng);
    m.ToScale(p);
    EXPECT_EQ(m, matrix4::Scale(p));
    m = RandomMatrix(rng);
    m.ToObjectLookAt(p, q, u);
    EXPECT_EQ(m, matrix4::ObjectLookAt(p, q, u));
    m = RandomMatrix(rng);
    m.ToObjectLookAt(p, q);
    EXPECT_EQ(m, matrix4::ObjectLookAt(p, q, point3::UnitY));
    m = RandomMatrix(rng);
    m.ToCameraLookAt(p, q, u);
    EXPECT_EQ(m, matrix4::CameraLookAt(p, q, u));
    m = RandomMatrix(rng);
    m.ToCameraLookAt(p, q);
    EXPECT_EQ(m, matrix4::CameraLookAt(p, q, point3::UnitY));
    const matrix4 r = rng.Rigid();
    m = RandomMatrix(rng);
    m.ToInverse(r);
    EXPECT_EQ(m, matrix4::Inverse(r));
    EXPECT_LT(MaxAbsDiff(m * r, matrix4::Identity), 1e-5f);
  }
}

TEST(Matrix4Props, MatrixTimesPointIsRowVector) {
  Rng rng(508);
  for (int i = 0; i < 500; ++i) {
    const matrix4 m = RandomAffine(rng);
    const point3 v = rng.Point();
    EXPECT_EQ(m * v, v * m);
    EXPECT_EQ(TransformPoint(v, m), v * m);
    const point4 h(v, rng.Uniform(-2, 2));
    EXPECT_EQ(m * h, h * m);
    // Row-vector semantics: (v * a) * b == v * (a * b).
    const matrix4 b = rng.Rigid();
    EXPECT_TRUE(ApproxEqual((v * m) * b, v * (m * b), 1e-4f * (1.0f + (v * m).Mag())));
  }
}

TEST(Matrix4Props, MatMultAliasing) {
  Rng rng(509);
  for (int i = 0; i < 500; ++i) {
    const matrix4 a = RandomMatrix(rng), b = RandomMatrix(rng);
    const matrix4 ab = a * b;
    matrix4 x = a;
    MatMult(x, x, b);  // out aliases a
    EXPECT_EQ(x, ab);
    matrix4 y = b;
    MatMult(y, a, y);  // out aliases b
    EXPECT_EQ(y, ab);
    matrix4 z = a;
    MatMult(z, z, z);  // out aliases both
    EXPECT_EQ(z, a * a);
    matrix4 w = a;
    w *= b;
    EXPECT_EQ(w, ab);
  }
}

// ---------------------------------------------------------------------------------------------
// Degenerate input, as documented in matrix4.hpp.

void ExpectProperFrame(const point3& loc, const point3& target, const point3& up) {
  SCOPED_TRACE(testing::Message() << "loc " << loc << " target " << target << " up " << up);
  const matrix4 o = matrix4::ObjectLookAt(loc, target, up);
  const matrix4 c = matrix4::CameraLookAt(loc, target, up);
  for (const matrix4& m : {o, c}) {
    EXPECT_TRUE(IsFinite(m)) << m;
    EXPECT_LT(OrthoError(m), 1e-5f) << m;
    EXPECT_NEAR(matrix4::Determinant(m), 1.0f, 1e-5f) << m;
  }
  const point3 dir = target - loc;
  const point3 expectA = dir.MagSquared() > 0.0f ? dir.Normalized() : point3::UnitZ;
  EXPECT_TRUE(ApproxEqual(o.GetA(), expectA, 1e-6f)) << o;
  EXPECT_EQ(o.GetLoc(), loc);
  EXPECT_LT(MaxAbsDiff(o * c, matrix4::Identity), 1e-4f);
}

TEST(Matrix4Degenerate, LookAtUpParallelToView) {
  const point3 loc(1.0f, 2.0f, 3.0f);
  // Along y with up = +y: the fallback must not pick y again.
  ExpectProperFrame(loc, loc + point3(0, 5, 0), point3::UnitY);
  ExpectProperFrame(loc, loc + point3(0, -5, 0), point3::UnitY);
  ExpectProperFrame(loc, loc + point3(0, 5, 0), point3(0, -2, 0));
  Rng rng(601);
  for (int i = 0; i < 200; ++i) {
    const point3 dir = rng.UnitVector() * rng.Uniform(0.1f, 20.0f);
    ExpectProperFrame(loc, loc + dir, dir * 3.0f);   // parallel
    ExpectProperFrame(loc, loc + dir, -dir * 0.5f);  // anti-parallel
    // Nearly parallel within 1e-7 radians.
    const point3 perp = (dir ^ rng.UnitVector()).Normalized();
    const point3 d = dir.Normalized();
    ExpectProperFrame(loc, loc + dir, d + perp * 1e-7f);
    ExpectProperFrame(loc, loc + dir, -d + perp * 1e-7f);
  }
}

TEST(Matrix4Degenerate, LookAtZeroUpAndCoincidentPoints) {
  const point3 loc(-4.0f, 0.5f, 7.0f);
  ExpectProperFrame(loc, loc + point3(1, 2, 3), point3::Zero);
  ExpectProperFrame(loc, loc + point3(0, 1, 0), point3::Zero);
  ExpectProperFrame(loc, loc, point3::UnitY);  // view direction falls back to +z
  ExpectProperFrame(loc, loc, point3::UnitZ);  // ... and then up is parallel to it
  ExpectProperFrame(loc, loc, point3::Zero);
  ExpectProperFrame(point3::Zero, point3::Zero, point3(1e-30f, 0, 0));
}

// Just outside the fallback cone (about 1e-5 rad) up is used as given; the frame must still be
// orthonormal: a rotation may not shear.
TEST(Matrix4Degenerate, LookAtUpJustOutsideFallbackStaysOrthonormal) {
  Rng rng(602);
  for (double ang : {1e-3, 1e-4, 3e-5, 1.5e-5}) {
    float worst = 0.0f;
    for (int i = 0; i < 100; ++i) {
      const point3 d = rng.UnitVector();
      const point3 perp = (d ^ rng.UnitVector()).Normalized();
      if (!(perp.MagSquared() > 0.5f)) continue;
      const point3 up = d * Cosf(ang) + perp * Sinf(ang);
      const point3 loc(1, 2, 3), target = loc + d * 4.0f;
      const matrix4 m = matrix4::ObjectLookAt(loc, target, up);
      EXPECT_TRUE(IsFinite(m));
      worst = std::fmax(worst, OrthoError(m));
      // Control: the bound is attainable in float. Gram-Schmidt, then rebuilding n and o from
      // cross products of unit vectors ~90 degrees apart, loses no orthogonality.
      point3 o = (up - d * (up * d)).Normalized();
      const point3 n = (o ^ d).Normalized();
      o = (d ^ n);
      matrix4 control;
      control.SetN(n);
      control.SetO(o);
      control.SetA(d);
      EXPECT_LT(OrthoError(control), 1e-6f);
    }
    EXPECT_LT(worst, 1e-5f) << "up " << ang << " rad from the view direction";
  }
}

TEST(Matrix4Degenerate, SingularMatricesHaveNoInverse) {
  Rng rng(603);
  for (int i = 0; i < 200; ++i) {
    const matrix4 base = WellConditioned(rng);
    const int r = i % 4, s = (i + 1 + i / 4 % 3) % 4;
    matrix4 zeroRow = base;
    zeroRow.SetRow(r, point4(0, 0, 0, 0));
    EXPECT_FALSE(matrix4::InverseGeneral(zeroRow).has_value()) << zeroRow;
    matrix4 dup = base;
    dup.SetRow(s, dup.Row(r));
    EXPECT_FALSE(matrix4::InverseGeneral(dup).has_value()) << dup;
    int t = 0;  // a third row, distinct from r and s
    while (t == r || t == s) ++t;
    matrix4 combo = base;  // row s becomes a combination of rows r and t
    combo.SetRow(s, base.Row(r) * 0.75f + base.Row(t) * -1.5f);
    EXPECT_FALSE(matrix4::InverseGeneral(combo).has_value()) << combo;
    // Rank 3 planar projections: flatten then rotate, and a shadow matrix.
    const matrix4 flat = rng.Rigid() * matrix4::Scale(point3(1.0f, 1.0f, 0.0f)) * rng.Rigid();
    EXPECT_FALSE(matrix4::InverseGeneral(flat).has_value()) << flat;
    const point3 n = rng.UnitVector();
    const point4 plane(n, rng.Uniform(-2, 2)), light(rng.Point(), 1.0f);
    const float pl = plane * light;
    matrix4 shadow;  // p' = (P.L) p - (p.P) L
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) shadow(a, b) = (a == b ? pl : 0.0f) - plane[a] * light[b];
    EXPECT_FALSE(matrix4::InverseGeneral(shadow).has_value()) << shadow;
    // The light is projected to nothing: the matrix really is rank 3.
    EXPECT_LT(std::fabs((light * shadow).Xyz().Mag()),
              1e-3f * (1.0f + std::fabs(pl)) * light.Xyz().Mag());
  }
  const matrix4 zero(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0);
  EXPECT_FALSE(matrix4::InverseGeneral(zero).has_value());
}

TEST(Matrix4Degenerate, NearSingularHasNoInverse) {
  Rng rng(604);
  for (int i = 0; i < 200; ++i) {
    matrix4 m = WellConditioned(rng);
    const float eps = i % 2 ? 1e-9f : 1e-7f;
    const point4 noise(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1),
                       rng.Uniform(-1, 1));
    m.SetRow(2, m.Row(0) + noise * eps);
    EXPECT_FALSE(matrix4::InverseGeneral(m).has_value()) << m;
  }
}

TEST(Matrix4Degenerate, ModeratelyConditionedIsInverted) {
  Rng rng(605);
  for (int i = 0; i < 200; ++i) {
    matrix4 m = WellConditioned(rng, 10.0);
    const point4 noise(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1),
                       rng.Uniform(-1, 1));
    const point4 base = m.Row(3);
    m.SetRow(1, base + noise * 1e-3f);
    // det is linear in the perturbation: rescale it so |det| / Hadamard is about 1e-3.
    const double r0 = std::fabs(DeterminantD(ToD(m))) / HadamardD(ToD(m));
    if (r0 < 1e-7) continue;  // noise nearly in the span of the other rows
    m.SetRow(1, base + noise * static_cast<float>(1e-3 * 1e-3 / r0));
    const double ratio = std::fabs(DeterminantD(ToD(m))) / HadamardD(ToD(m));
    ASSERT_GT(ratio, 3e-4) << "test setup";
    ASSERT_LT(ratio, 3e-3) << "test setup";
    const auto inv = matrix4::InverseGeneral(m);
    ASSERT_TRUE(inv.has_value()) << m << "\nratio " << ratio;
    EXPECT_TRUE(IsFinite(*inv));
    // Residual of a stable inverse grows with the condition number (~1e3 here).
    const float cond = static_cast<float>(CondD(m));
    EXPECT_LT(MaxAbsDiff(m * *inv, matrix4::Identity), 1e-6f * cond) << m << "\ncond " << cond;
    EXPECT_LT(MaxAbsDiff(m * *inv, matrix4::Identity), 1e-2f);
  }
  // A stricter caller-chosen tolerance rejects the same kind of matrix.
  matrix4 m = matrix4::Identity;
  m.SetRow(1, point4(1e-3f, 1.0f, 0, 0) * 1.0f + m.Row(0));
  EXPECT_TRUE(matrix4::InverseGeneral(m).has_value());
  EXPECT_FALSE(matrix4::InverseGeneral(m, 0.9f).has_value());
}

void ExpectScaledInverse(float s, Rng& rng) {
  for (int i = 0; i < 20; ++i) {
    const matrix4 m = i == 0 ? matrix4::Scale(s) : matrix4::Scale(s) * rng.Rigid();
    SCOPED_TRACE(testing::Message() << "scale " << s << "\n" << m);
    const auto exact = InverseD(ToD(m));
    ASSERT_TRUE(exact.has_value());
    // Far from singular by the documented bound (1e-6): |det| / Hadamard >= 1 / (1 + |loc|).
    ASSERT_GT(std::fabs(DeterminantD(ToD(m))) / HadamardD(ToD(m)), 1e-2);
    const auto inv = matrix4::InverseGeneral(m);
    ASSERT_TRUE(inv.has_value());
    EXPECT_TRUE(IsFinite(*inv));
    EXPECT_LT(RowwiseError(*inv, *exact), 1e-5);
  }
}

// The 3x3 part scaled by s, row 4 not: the pre-scaling by the largest entry cannot bring all
// rows to unit size at once.
TEST(Matrix4Degenerate, HugeAndTinyUniformScalesAreInverted) {
  Rng rng(606);
  for (float s : {1e-15f, 1e15f, 1e30f}) ExpectScaledInverse(s, rng);
}

TEST(Matrix4Degenerate, NonFiniteEntriesHaveNoInverse) {
  const float bad[] = {std::numeric_limits<float>::quiet_NaN(),
                       std::numeric_limits<float>::infinity(),
                       -std::numeric_limits<float>::infinity()};
  for (float b : bad) {
    for (int i = 0; i < 16; ++i) {
      matrix4 m = matrix4::Scale(2.0f) * matrix4::Translation(point3(1, 2, 3));
      m.Data()[i] = b;
      EXPECT_FALSE(matrix4::InverseGeneral(m).has_value()) << m;
    }
  }
}

TEST(Matrix4Degenerate, NormalMatrixOfFlatteningScale) {
  Rng rng(607);
  for (int i = 0; i < 100; ++i) {
    const matrix4 r = rng.Rigid();
    // Flatten z: the surface becomes the plane spanned by r's n and o; its normal is r's a.
    const matrix4 m =
        matrix4::Scale(point3(rng.Uniform(0.5f, 2.0f), rng.Uniform(0.5f, 2.0f), 0.0f)) * r;
    const normalMatrix nm = matrix4::NormalMatrix(m);
    EXPECT_TRUE(IsFinite(nm.Matrix())) << nm.Matrix();
    const point3 n = TransformNormal(point3::UnitZ, nm);
    EXPECT_TRUE(IsFinite(n));
    EXPECT_NEAR(std::fabs(n * r.GetA()), 1.0f, 1e-5f) << nm.Matrix();
    // The limit of the non-singular case Scale(., ., eps): same direction.
    const matrix4 thin = matrix4::Scale(point3(m.GetN().Mag(), m.GetO().Mag(), 1e-3f)) * r;
    EXPECT_GT(n * TransformNormal(point3::UnitZ, matrix4::NormalMatrix(thin)), 0.999f);
  }
  for (const point3& s : {point3(0, 0, 0), point3(1, 0, 0), point3(0, 3, 0), point3(1, 1, 0)}) {
    const normalMatrix nm = matrix4::NormalMatrix(matrix4::Scale(s));
    EXPECT_TRUE(IsFinite(nm.Matrix())) << nm.Matrix();
    EXPECT_TRUE(IsFinite(TransformNormal(point3(0.3f, 0.4f, 0.5f), nm)));
  }
}

TEST(Matrix4Degenerate, AxisAngleZeroAxisIsIdentity) {
  EXPECT_EQ(matrix4::AxisAngle(point3::Zero, 1.0f), matrix4::Identity);
  EXPECT_EQ(matrix4::AxisAngle(point3::Zero, 0.0f), matrix4::Identity);
  matrix4 m = matrix4::Scale(3.0f);
  m.ToAxisAngle(point3::Zero, 2.0f);
  EXPECT_EQ(m, matrix4::Identity);
}

}  // namespace
}  // namespace gimbal
