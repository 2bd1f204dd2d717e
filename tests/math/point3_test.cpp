// point3 / point4: arithmetic, dot (`*`), cross (`^`), lengths, normalization, projection.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::Rng;

TEST(Point3, DefaultIsZeroAndIndexing) {
  const point3 z;
  EXPECT_EQ(z, point3(0.0f, 0.0f, 0.0f));
  point3 p(1.0f, 2.0f, 3.0f);
  EXPECT_EQ(p[0], 1.0f);
  EXPECT_EQ(p[1], 2.0f);
  EXPECT_EQ(p[2], 3.0f);
  p[1] = 5.0f;
  EXPECT_EQ(p.y, 5.0f);
  EXPECT_EQ(point3::UnitX, point3(1, 0, 0));
  EXPECT_EQ(point3::UnitY, point3(0, 1, 0));
  EXPECT_EQ(point3::UnitZ, point3(0, 0, 1));
  EXPECT_EQ(point3::Zero, z);
}

TEST(Point3, ArithmeticOperators) {
  const point3 a(1.0f, -2.0f, 3.0f), b(4.0f, 5.0f, -6.0f);
  EXPECT_EQ(a + b, point3(5.0f, 3.0f, -3.0f));
  EXPECT_EQ(a - b, point3(-3.0f, -7.0f, 9.0f));
  EXPECT_EQ(-a, point3(-1.0f, 2.0f, -3.0f));
  EXPECT_EQ(a * 2.0f, point3(2.0f, -4.0f, 6.0f));
  EXPECT_EQ(2.0f * a, point3(2.0f, -4.0f, 6.0f));
  EXPECT_EQ(a / 2.0f, point3(0.5f, -1.0f, 1.5f));
  EXPECT_EQ(Mul(a, b), point3(4.0f, -10.0f, -18.0f));
  EXPECT_EQ(Min(a, b), point3(1.0f, -2.0f, -6.0f));
  EXPECT_EQ(Max(a, b), point3(4.0f, 5.0f, 3.0f));
  EXPECT_EQ(Lerp(a, b, 0.5f), point3(2.5f, 1.5f, -1.5f));

  point3 c = a;
  c += b;
  EXPECT_EQ(c, a + b);
  c -= b;
  EXPECT_EQ(c, a);
  c *= 3.0f;
  EXPECT_EQ(c, point3(3.0f, -6.0f, 9.0f));
  c /= 3.0f;
  EXPECT_TRUE(ApproxEqual(c, a, 1e-6f));
  EXPECT_NE(a, b);
}

TEST(Point3, DotIsStarCrossIsCaret) {
  const point3 a(1.0f, 2.0f, 3.0f), b(4.0f, -5.0f, 6.0f);
  EXPECT_EQ(a * b, 1.0f * 4.0f - 2.0f * 5.0f + 3.0f * 6.0f);
  EXPECT_EQ(Dot(a, b), a * b);
  // Cross product by the determinant formula, computed independently.
  EXPECT_EQ((a ^ b), point3(2.0f * 6.0f - 3.0f * -5.0f, 3.0f * 4.0f - 1.0f * 6.0f,
                            1.0f * -5.0f - 2.0f * 4.0f));
  EXPECT_EQ(Cross(a, b), (a ^ b));
  // Right-hand rule of the formula: x ^ y = z, y ^ z = x, z ^ x = y (left-handed frame: same
  // formula, only the picture is mirrored).
  EXPECT_EQ((point3::UnitX ^ point3::UnitY), point3::UnitZ);
  EXPECT_EQ((point3::UnitY ^ point3::UnitZ), point3::UnitX);
  EXPECT_EQ((point3::UnitZ ^ point3::UnitX), point3::UnitY);
  EXPECT_EQ((point3::UnitY ^ point3::UnitX), -point3::UnitZ);
}

TEST(Point3, CaretPrecedenceNeedsParentheses) {
  const point3 a(1.0f, 0.0f, 0.0f), b(0.0f, 1.0f, 0.0f), c(0.0f, 0.0f, 2.0f);
  // `^` binds looser than `+`: a ^ b + c parses as a ^ (b + c).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wparentheses"  // the unparenthesized form is the point here
  const point3 loose = a ^ b + c;
#pragma GCC diagnostic pop
  EXPECT_EQ(loose, (a ^ (b + c)));
  EXPECT_NE(loose, (a ^ b) + c);
  // And `*` (dot) binds tighter than `^`: (a ^ b) * c needs its parentheses.
  EXPECT_EQ((a ^ b) * c, 2.0f);
}

TEST(Point3, CrossAndDotPropertiesRandom) {
  Rng rng(101);
  for (int i = 0; i < 1000; ++i) {
    const point3 a = rng.Point(), b = rng.Point();
    const point3 c = (a ^ b);
    const float scale = a.Mag() * b.Mag();
    // Perpendicular to both inputs.
    EXPECT_NEAR(c * a, 0.0f, 1e-5f * scale * a.Mag());
    EXPECT_NEAR(c * b, 0.0f, 1e-5f * scale * b.Mag());
    // |a x b|^2 + (a.b)^2 = |a|^2 |b|^2 (Lagrange's identity), in double.
    const double lhs = static_cast<double>(c.MagSquared()) +
                       static_cast<double>(a * b) * static_cast<double>(a * b);
    const double rhs = static_cast<double>(a.MagSquared()) * static_cast<double>(b.MagSquared());
    EXPECT_NEAR(lhs, rhs, 1e-5 * rhs);
    // Anticommutative, and matches GLM.
    EXPECT_EQ((b ^ a), -c);
    const glm::vec3 g = glm::cross(test::ToGlm(a), test::ToGlm(b));
    EXPECT_NEAR(c.x, g.x, 1e-4f);
    EXPECT_NEAR(c.y, g.y, 1e-4f);
    EXPECT_NEAR(c.z, g.z, 1e-4f);
    EXPECT_NEAR(a * b, glm::dot(test::ToGlm(a), test::ToGlm(b)), 1e-4f);
  }
}

TEST(Point3, MagAndMagSquared) {
  const point3 p(3.0f, 4.0f, 12.0f);
  EXPECT_EQ(p.MagSquared(), 169.0f);
  EXPECT_EQ(p.Mag(), 13.0f);
  EXPECT_EQ(point3().Mag(), 0.0f);
  EXPECT_EQ(Distance(point3(1, 1, 1), point3(4, 5, 13)), 13.0f);
  EXPECT_EQ(DistanceSquared(point3(1, 1, 1), point3(4, 5, 13)), 169.0f);
}

TEST(Point3, NormalizeGivesUnitLengthSameDirection) {
  Rng rng(102);
  for (int i = 0; i < 1000; ++i) {
    const point3 p = rng.Point(100.0f);
    if (p.MagSquared() < 1e-6f) continue;
    const point3 n = p.Normalized();
    EXPECT_NEAR(n.Mag(), 1.0f, 1e-6f);
    // Same direction: parallel (cross ~ 0) and positive dot.
    EXPECT_NEAR((n ^ p).Mag(), 0.0f, 1e-5f * p.Mag());
    EXPECT_GT(n * p, 0.0f);
    point3 q = p;
    point3& ref = q.Normalize();
    EXPECT_EQ(&ref, &q);  // returns *this for chaining
    EXPECT_EQ(q, n);
  }
  // Tiny and huge vectors still normalize (no under/overflow for these magnitudes).
  EXPECT_NEAR(point3(1e-15f, 0, 0).Normalized().x, 1.0f, 1e-6f);
  EXPECT_NEAR(point3(0, 3e15f, 4e15f).Normalized().z, 0.8f, 1e-6f);
}

TEST(Point3, NormalizeZeroStaysZeroNoNaN) {
  point3 z;
  z.Normalize();
  EXPECT_EQ(z, point3::Zero);
  const point3 n = point3::Zero.Normalized();
  EXPECT_EQ(n, point3::Zero);
  EXPECT_TRUE(IsFinite(n));
}

// "Scales to unit length" for any finite non-zero vector, including ones whose squared length
// overflows (|v| > ~1.8e19) or underflows (|v| < ~1e-19) in float.
TEST(Point3, NormalizeBeyondSquaredRange) {
  const point3 big = point3(3e20f, 0.0f, 4e20f).Normalized();
  EXPECT_TRUE(ApproxEqual(big, point3(0.6f, 0.0f, 0.8f), 1e-6f)) << big;
  const point3 small = point3(0.0f, 3e-23f, -4e-23f).Normalized();
  EXPECT_TRUE(ApproxEqual(small, point3(0.0f, 0.6f, -0.8f), 1e-6f)) << small;
}

TEST(Point3, ApproxEqualToleranceAndNaN) {
  const point3 a(1.0f, 2.0f, 3.0f);
  EXPECT_TRUE(ApproxEqual(a, point3(1.0f + 0.5e-5f, 2.0f, 3.0f)));
  EXPECT_FALSE(ApproxEqual(a, point3(1.0f, 2.0f + 2e-5f, 3.0f)));
  EXPECT_TRUE(ApproxEqual(a, point3(1.0f, 2.0f, 3.05f), 0.1f));
  EXPECT_FALSE(ApproxEqual(a, point3(1.0f, 2.0f, 3.2f), 0.1f));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(ApproxEqual(a, point3(nan, 2.0f, 3.0f)));
  EXPECT_FALSE(ApproxEqual(point3(nan, nan, nan), point3(nan, nan, nan)));
  EXPECT_FALSE(IsFinite(point3(0.0f, std::numeric_limits<float>::infinity(), 0.0f)));
  EXPECT_TRUE(IsFinite(a));
}

TEST(Point3, Printing) {
  std::ostringstream os;
  os << point3(1.0f, -2.5f, 3.0f);
  EXPECT_EQ(os.str(), "(1, -2.5, 3)");
}

TEST(Point4, OperatorsAndDot) {
  const point4 a(1.0f, 2.0f, 3.0f, 4.0f), b(-1.0f, 0.5f, 2.0f, -2.0f);
  EXPECT_EQ(a + b, point4(0.0f, 2.5f, 5.0f, 2.0f));
  EXPECT_EQ(a - b, point4(2.0f, 1.5f, 1.0f, 6.0f));
  EXPECT_EQ(-a, point4(-1.0f, -2.0f, -3.0f, -4.0f));
  EXPECT_EQ(a * 2.0f, point4(2.0f, 4.0f, 6.0f, 8.0f));
  EXPECT_EQ(2.0f * a, a * 2.0f);
  EXPECT_EQ(a * b, -1.0f + 1.0f + 6.0f - 8.0f);  // 4D dot
  EXPECT_EQ(Lerp(a, b, 0.5f), point4(0.0f, 1.25f, 2.5f, 1.0f));
  point4 c = a;
  c += b;
  EXPECT_EQ(c, a + b);
  c -= b;
  EXPECT_EQ(c, a);
  c *= 0.5f;
  EXPECT_EQ(c, point4(0.5f, 1.0f, 1.5f, 2.0f));
  EXPECT_EQ(point4(point3(1, 2, 3), 7.0f), point4(1, 2, 3, 7));
  EXPECT_EQ(a.Xyz(), point3(1, 2, 3));
  EXPECT_EQ(a[0], 1.0f);
  EXPECT_EQ(a[3], 4.0f);
  EXPECT_NE(a, b);
  EXPECT_TRUE(ApproxEqual(a, point4(1.0f, 2.0f, 3.0f, 4.0f + 5e-6f)));
  EXPECT_FALSE(ApproxEqual(a, point4(1.0f, 2.0f, 3.0f, 4.1f)));
}

TEST(Point4, ProjectDividesByW) {
  EXPECT_EQ(point4(2.0f, -4.0f, 6.0f, 2.0f).Project(), point3(1.0f, -2.0f, 3.0f));
  EXPECT_EQ(point4(1.0f, 2.0f, 3.0f, 1.0f).Project(), point3(1.0f, 2.0f, 3.0f));
  // Homogeneous scaling does not change the projected point.
  Rng rng(103);
  for (int i = 0; i < 200; ++i) {
    const point3 p = rng.Point();
    const float w = rng.Uniform(0.1f, 10.0f) * (i % 2 ? 1.0f : -1.0f);
    EXPECT_TRUE(ApproxEqual(point4(p * w, w).Project(), p, 1e-5f * (1.0f + p.Mag())));
  }
}

}  // namespace
}  // namespace gimbal
