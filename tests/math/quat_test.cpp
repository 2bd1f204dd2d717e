// quat: conversions, product order, rotation of vectors, interpolation; GLM as the oracle.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::FromGlm;
using test::Rng;
using test::ToGlm;

glm::quat ToGlmQ(const quat& q) { return glm::quat(q.w, q.x, q.y, q.z); }  // glm: (w, x, y, z)
quat FromGlmQ(const glm::quat& g) { return quat(g.x, g.y, g.z, g.w); }

float MaxAbsDiff(const matrix4& a, const matrix4& b) {
  float e = 0.0f;
  for (int i = 0; i < 16; ++i) e = std::fmax(e, std::fabs(a.Data()[i] - b.Data()[i]));
  return e;
}

// Uniform on the unit 3-sphere, both signs of w.
quat RandomUnitQuat(Rng& rng) {
  for (;;) {
    const quat q(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    const float m2 = q.MagSquared();
    if (m2 > 1e-2f && m2 <= 1.0f) return q * (1.0f / std::sqrt(m2));
  }
}

// Rotation angle in [0, pi] between two unit quaternions (as rotations), in double; the atan2
// form stays accurate near 0 where acos does not.
double AngleBetween(const quat& a, const quat& b) {
  const quat r = a.Conjugate() * b;
  const double v = std::sqrt(static_cast<double>(r.x) * r.x + static_cast<double>(r.y) * r.y +
                             static_cast<double>(r.z) * r.z);
  return 2.0 * std::atan2(v, std::fabs(static_cast<double>(r.w)));
}

double AngleBetween(const point3& a, const point3& b) {
  return std::atan2(static_cast<double>((a ^ b).Mag()), static_cast<double>(a * b));
}

bool IsFinite(const quat& q) {
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w);
}

// ---------------------------------------------------------------------------------------------

TEST(Quat, DefaultIsIdentity) {
  const quat q;
  EXPECT_EQ(q, quat(0, 0, 0, 1));
  EXPECT_EQ(q.ToMatrix(), matrix4::Identity);
  const point3 v(1.0f, -2.0f, 3.0f);
  EXPECT_EQ(q.Rotate(v), v);
}

TEST(Quat, AxisAngleMatchesGlmAngleAxis) {
  Rng rng(701);
  for (int i = 0; i < 500; ++i) {
    const point3 axis = rng.UnitVector();
    const float t = rng.Angle() * 2.0f;
    const quat q = quat::AxisAngle(axis * rng.Uniform(0.5f, 3.0f), t);  // axis length is irrelevant
    const glm::quat g = glm::angleAxis(t, ToGlm(axis));
    // Same storage convention: identical components, not just the same rotation.
    EXPECT_TRUE(ApproxEqual(q, FromGlmQ(g), 1e-6f)) << q << " vs " << FromGlmQ(g);
    EXPECT_LT(MaxAbsDiff(q.ToMatrix(), FromGlm(glm::mat4_cast(g))), 2e-6f);
    EXPECT_NEAR(q.Mag(), 1.0f, 1e-6f);
  }
  // Positive angles follow matrix4's convention: a quarter turn about z takes x to y.
  EXPECT_TRUE(ApproxEqual(quat::AxisAngle(point3::UnitZ, kHalfPi).Rotate(point3::UnitX),
                          point3::UnitY, 1e-6f));
  EXPECT_EQ(quat::AxisAngle(point3::Zero, 1.0f), quat());
}

TEST(Quat, ToMatrixEqualsAxisAngleMatrix) {
  Rng rng(702);
  for (int i = 0; i < 500; ++i) {
    const point3 axis = rng.Point(3.0f);
    if (axis.Mag() < 0.1f) continue;
    const float t = rng.Angle() * 2.0f;
    const matrix4 m = quat::AxisAngle(axis, t).ToMatrix();
    EXPECT_LT(MaxAbsDiff(m, matrix4::AxisAngle(axis, t)), 2e-6f) << i;
  }
}

TEST(Quat, FromMatrixRoundTripsRandom) {
  Rng rng(703);
  for (int i = 0; i < 2000; ++i) {
    const quat q = RandomUnitQuat(rng);
    const matrix4 m = q.ToMatrix();
    const quat back = quat::FromMatrix(m);
    EXPECT_TRUE(SameRotation(back, q, 2e-6f)) << q << " -> " << back;
    EXPECT_NEAR(back.Mag(), 1.0f, 1e-6f);
    // GLM's matrix-to-quaternion agrees (up to sign).
    EXPECT_TRUE(SameRotation(FromGlmQ(glm::quat_cast(ToGlm(m))), back, 5e-6f));
  }
}

TEST(Quat, FromMatrixRoundTripsNearZeroAndPi) {
  Rng rng(704);
  const point3 axes[] = {point3::UnitX,
                         point3::UnitY,
                         point3::UnitZ,
                         -point3::UnitX,
                         point3(1, 1, 0).Normalized(),
                         point3(1, -1, 1).Normalized()};
  const float angles[] = {0.0f,        1e-6f, 1e-4f, -1e-3f,     kPi - 1e-3f,
                          kPi - 1e-4f, kPi,   -kPi,  kPi + 1e-4f};
  auto check = [](const point3& axis, float t) {
    const quat q = quat::AxisAngle(axis, t);
    const quat back = quat::FromMatrix(q.ToMatrix());
    EXPECT_TRUE(SameRotation(back, q, 2e-6f))
        << "axis " << axis << " angle " << t << ": " << q << " -> " << back;
    EXPECT_TRUE(IsFinite(back));
    // Compare as matrices too: the rotation itself, independent of sign.
    EXPECT_LT(MaxAbsDiff(back.ToMatrix(), q.ToMatrix()), 4e-6f);
  };
  for (const point3& a : axes)
    for (float t : angles) check(a, t);
  for (int i = 0; i < 300; ++i) {
    const point3 a = rng.UnitVector();
    for (float t : angles) check(a, t);
  }
  // Exactly pi: w is exactly zero.
  for (int i = 0; i < 300; ++i) {
    const point3 a = rng.UnitVector();
    const quat q(a.x, a.y, a.z, 0.0f);
    EXPECT_TRUE(SameRotation(quat::FromMatrix(q.ToMatrix()), q, 2e-6f)) << q;
  }
}

TEST(Quat, FromMatrixIgnoresScaleAndTranslation) {
  Rng rng(705);
  for (int i = 0; i < 300; ++i) {
    const quat q = RandomUnitQuat(rng);
    const point3 s(rng.Uniform(0.1f, 10.0f), rng.Uniform(0.1f, 10.0f), rng.Uniform(0.1f, 10.0f));
    const matrix4 m = matrix4::Scale(s) * q.ToMatrix() * matrix4::Translation(rng.Point());
    EXPECT_TRUE(SameRotation(quat::FromMatrix(m), q, 5e-6f)) << q;
  }
}

TEST(Quat, ProductOrderMatchesMatrices) {
  Rng rng(706);
  for (int i = 0; i < 1000; ++i) {
    const quat a = RandomUnitQuat(rng), b = RandomUnitQuat(rng);
    const quat ab = a * b;
    EXPECT_LT(MaxAbsDiff(ab.ToMatrix(), a.ToMatrix() * b.ToMatrix()), 5e-6f) << i;
    // a then b: Hamilton b a, i.e. glm's b * a.
    EXPECT_TRUE(ApproxEqual(ab, FromGlmQ(ToGlmQ(b) * ToGlmQ(a)), 2e-6f));
    const point3 v = rng.Point();
    EXPECT_TRUE(ApproxEqual(ab.Rotate(v), b.Rotate(a.Rotate(v)), 2e-5f));
    // Rotations do not commute: the reverse order is a different rotation.
    if (AngleBetween(a, b) > 0.5 && i % 7 == 0) {
      EXPECT_FALSE(SameRotation(b * a, ab, 1e-3f)) << a << " " << b;
    }
  }
  // Quarter turn about z, then about x: x -> y -> z.
  const quat z = quat::AxisAngle(point3::UnitZ, kHalfPi),
             x = quat::AxisAngle(point3::UnitX, kHalfPi);
  EXPECT_TRUE(ApproxEqual((z * x).Rotate(point3::UnitX), point3::UnitZ, 1e-6f));
}

TEST(Quat, RotateEqualsMatrix) {
  Rng rng(707);
  for (int i = 0; i < 1000; ++i) {
    const quat q = RandomUnitQuat(rng);
    const point3 v = rng.Point();
    const point3 r = q.Rotate(v);
    EXPECT_TRUE(ApproxEqual(r, v * q.ToMatrix(), 2e-5f)) << q << " " << v;
    const glm::vec3 g = ToGlmQ(q) * ToGlm(v);
    EXPECT_TRUE(ApproxEqual(r, point3(g.x, g.y, g.z), 2e-5f));
    EXPECT_NEAR(r.Mag(), v.Mag(), 1e-5f * (1.0f + v.Mag()));
  }
}

TEST(Quat, ConjugateAndInverseUndoRotation) {
  Rng rng(708);
  for (int i = 0; i < 1000; ++i) {
    const quat q = RandomUnitQuat(rng);
    const point3 v = rng.Point();
    EXPECT_TRUE(ApproxEqual(q.Conjugate().Rotate(q.Rotate(v)), v, 2e-5f));
    EXPECT_TRUE(ApproxEqual(q.Inverse().Rotate(q.Rotate(v)), v, 2e-5f));
    EXPECT_TRUE(ApproxEqual(q * q.Inverse(), quat(), 1e-6f));
    EXPECT_TRUE(ApproxEqual(q.Inverse() * q, quat(), 1e-6f));
    EXPECT_LT(MaxAbsDiff(q.Conjugate().ToMatrix(), matrix4::Transpose(q.ToMatrix())), 2e-6f);
    // Non-unit: the inverse divides by |q|^2, the conjugate does not.
    const quat s = q * 3.0f;
    EXPECT_TRUE(ApproxEqual(s * s.Inverse(), quat(), 1e-6f));
    EXPECT_TRUE(ApproxEqual(s.Inverse(), q.Conjugate() * (1.0f / 3.0f), 1e-6f));
  }
  EXPECT_EQ(quat(1, 2, 3, 4).Conjugate(), quat(-1, -2, -3, 4));
  EXPECT_EQ(quat(0, 0, 0, 0).Inverse(), quat(0, 0, 0, 0));
}

TEST(Quat, NormalizeAndZero) {
  quat z(0, 0, 0, 0);
  z.Normalize();
  EXPECT_EQ(z, quat());
  EXPECT_EQ(quat(0, 0, 0, 0).Normalized(), quat());
  const quat q(1.0f, -2.0f, 2.0f, 4.0f);
  EXPECT_FLOAT_EQ(q.Mag(), 5.0f);
  EXPECT_FLOAT_EQ(q.MagSquared(), 25.0f);
  EXPECT_TRUE(ApproxEqual(q.Normalized(), quat(0.2f, -0.4f, 0.4f, 0.8f), 1e-7f));
  EXPECT_EQ(q.Normalized(), quat(q).Normalize());
}

// ---------------------------------------------------------------------------------------------
// Interpolation.

TEST(QuatSlerp, Endpoints) {
  Rng rng(801);
  for (int i = 0; i < 1000; ++i) {
    const quat a = RandomUnitQuat(rng), b = RandomUnitQuat(rng);
    EXPECT_TRUE(ApproxEqual(Slerp(a, b, 0.0f), a, 2e-6f)) << a << " " << b;
    EXPECT_TRUE(SameRotation(Slerp(a, b, 1.0f), b, 2e-6f)) << a << " " << b;
    EXPECT_TRUE(ApproxEqual(Nlerp(a, b, 0.0f), a, 2e-6f));
    EXPECT_TRUE(SameRotation(Nlerp(a, b, 1.0f), b, 2e-6f));
  }
}

TEST(QuatSlerp, UnitLengthAndConstantSpeedAlongShortestArc) {
  Rng rng(802);
  for (int i = 0; i < 500; ++i) {
    const quat a = RandomUnitQuat(rng), b = RandomUnitQuat(rng);
    const double total = AngleBetween(a, b);  // shortest, in [0, pi]
    for (int k = 0; k <= 10; ++k) {
      const float t = 0.1f * static_cast<float>(k);
      const quat s = Slerp(a, b, t);
      EXPECT_NEAR(s.Mag(), 1.0f, 2e-6f);
      EXPECT_NEAR(AngleBetween(a, s), t * total, 2e-5) << a << " " << b << " t " << t;
      EXPECT_NEAR(AngleBetween(s, b), (1.0 - t) * total, 2e-5);
      // q and -q are the same rotation: slerping toward -b gives the same path.
      EXPECT_TRUE(SameRotation(Slerp(a, -b, t), s, 2e-6f));
      EXPECT_NEAR(Nlerp(a, b, t).Mag(), 1.0f, 2e-6f);
    }
  }
}

TEST(QuatSlerp, MatchesGlmSlerp) {
  Rng rng(803);
  for (int i = 0; i < 1000; ++i) {
    const quat a = RandomUnitQuat(rng), b = RandomUnitQuat(rng);
    const float t = rng.Uniform(0.0f, 1.0f);
    const quat g = FromGlmQ(glm::slerp(ToGlmQ(a), ToGlmQ(b), t));
    // Both flip b onto a's hemisphere, so the components match, not just the rotation.
    EXPECT_TRUE(ApproxEqual(Slerp(a, b, t), g, 5e-6f)) << a << " " << b << " t " << t;
  }
}

TEST(QuatSlerp, NearlyIdenticalInputs) {
  Rng rng(804);
  for (int i = 0; i < 500; ++i) {
    const quat a = RandomUnitQuat(rng);
    const float delta = rng.Uniform(1e-7f, 0.02f);  // dot(a, b) = cos(delta / 2) > 0.9999
    const quat b = a * quat::AxisAngle(rng.UnitVector(), delta);
    ASSERT_GT(Dot(a, b), 0.9999f);
    const double total = AngleBetween(a, b);
    for (float t : {0.0f, 0.25f, 0.5f, 0.9f, 1.0f}) {
      const quat s = Slerp(a, b, t);
      ASSERT_TRUE(IsFinite(s));
      EXPECT_NEAR(s.Mag(), 1.0f, 2e-6f);
      EXPECT_NEAR(AngleBetween(a, s), t * total, 2e-6) << "delta " << delta << " t " << t;
    }
  }
  // Identical inputs.
  const quat q = quat::AxisAngle(point3(1, 2, 3), 0.7f);
  for (float t : {0.0f, 0.3f, 1.0f}) EXPECT_TRUE(ApproxEqual(Slerp(q, q, t), q, 1e-6f));
}

TEST(QuatSlerp, NearlyOppositeInputs) {
  Rng rng(805);
  for (int i = 0; i < 500; ++i) {
    const quat q = RandomUnitQuat(rng);
    // -q is the same rotation as q; a tiny perturbation keeps it (almost) the same.
    const quat tiny(rng.Uniform(-1e-4f, 1e-4f), rng.Uniform(-1e-4f, 1e-4f),
                    rng.Uniform(-1e-4f, 1e-4f), rng.Uniform(-1e-4f, 1e-4f));
    const quat p = i % 2 ? -q : (-q + tiny).Normalized();
    for (float t : {0.0f, 0.3f, 0.5f, 1.0f}) {
      const quat s = Slerp(q, p, t);
      ASSERT_TRUE(IsFinite(s)) << q << " " << p;
      EXPECT_NEAR(s.Mag(), 1.0f, 2e-6f);
      EXPECT_LT(AngleBetween(s, q), 1e-3) << q << " " << p << " t " << t;
    }
  }
}

TEST(QuatSlerp, JustAboveLerpFallback) {
  // dot slightly below the fallback threshold: the sin formula must still be accurate.
  Rng rng(806);
  for (float d : {0.9990f, 0.9994f, 0.99949f, 0.99951f}) {
    const quat a = RandomUnitQuat(rng);
    const float half = std::acos(d);
    const quat b = a * quat::AxisAngle(rng.UnitVector(), 2.0f * half);
    const double total = AngleBetween(a, b);
    for (float t : {0.2f, 0.5f, 0.7f}) {
      const quat s = Slerp(a, b, t);
      EXPECT_NEAR(s.Mag(), 1.0f, 2e-6f) << "dot " << d << " t " << t;
      EXPECT_NEAR(AngleBetween(a, s), t * total, 1e-5) << "dot " << d << " t " << t;
      // Control: glm::slerp (sin of the same acos) keeps unit length here.
      EXPECT_NEAR(glm::length(glm::slerp(ToGlmQ(a), ToGlmQ(b), t)), 1.0f, 2e-6f);
    }
  }
}

TEST(QuatNlerp, UnitLengthShortestArcEndpoints) {
  Rng rng(807);
  for (int i = 0; i < 500; ++i) {
    const quat a = RandomUnitQuat(rng), b = RandomUnitQuat(rng);
    const double total = AngleBetween(a, b);
    double prev = -1.0;
    for (int k = 0; k <= 10; ++k) {
      const float t = 0.1f * static_cast<float>(k);
      const quat n = Nlerp(a, b, t);
      EXPECT_NEAR(n.Mag(), 1.0f, 2e-6f);
      EXPECT_TRUE(SameRotation(Nlerp(a, -b, t), n, 2e-6f));
      // Along the same (shortest) great arc, monotonically: not constant speed, but the
      // angle from a never overshoots the total.
      const double ang = AngleBetween(a, n);
      EXPECT_GE(ang, prev - 1e-6);
      EXPECT_LE(ang, total + 1e-5);
      EXPECT_NEAR(ang + AngleBetween(n, b), total, 2e-5);
      prev = ang;
    }
  }
}

// ---------------------------------------------------------------------------------------------

TEST(QuatFromTo, MapsFromToTo) {
  Rng rng(901);
  for (int i = 0; i < 1000; ++i) {
    const point3 from = rng.Point(), to = rng.Point();
    if (from.Mag() < 0.1f || to.Mag() < 0.1f) continue;
    const point3 f = from.Normalized(), t = to.Normalized();
    if (AngleBetween(f, t) > kPi - 0.1f) continue;  // nearly opposite: separate test
    const quat q = quat::FromTo(from, to);
    EXPECT_NEAR(q.Mag(), 1.0f, 1e-6f);
    EXPECT_TRUE(ApproxEqual(q.Rotate(f), t, 1e-5f)) << from << " -> " << to;
    // Shortest arc: rotates by exactly the angle between them, about an axis normal to both.
    EXPECT_NEAR(AngleBetween(quat(), q), AngleBetween(f, t), 1e-5);
    const point3 axis(q.x, q.y, q.z);
    EXPECT_NEAR(axis * f, 0.0f, 1e-5f);
    EXPECT_NEAR(axis * t, 0.0f, 1e-5f);
  }
}

TEST(QuatFromTo, IdenticalOppositeAndZero) {
  Rng rng(902);
  for (int i = 0; i < 300; ++i) {
    const point3 v = rng.Point();
    if (v.Mag() < 0.1f) continue;
    EXPECT_TRUE(SameRotation(quat::FromTo(v, v * 2.5f), quat(), 1e-6f)) << v;
    const quat q = quat::FromTo(v, -v);
    ASSERT_TRUE(IsFinite(q));
    EXPECT_NEAR(q.Mag(), 1.0f, 1e-6f);
    EXPECT_TRUE(ApproxEqual(q.Rotate(v.Normalized()), -v.Normalized(), 1e-5f)) << v;
    EXPECT_NEAR(AngleBetween(quat(), q), kPi, 1e-5);
  }
  for (const point3& a : {point3::UnitX, point3::UnitY, point3::UnitZ, -point3::UnitX}) {
    const quat q = quat::FromTo(a, -a);
    EXPECT_TRUE(ApproxEqual(q.Rotate(a), -a, 1e-6f)) << a;
  }
  EXPECT_EQ(quat::FromTo(point3::Zero, point3::UnitX), quat());
  EXPECT_EQ(quat::FromTo(point3::UnitX, point3::Zero), quat());
}

// Shortest arc computed in double, rounded to a float quaternion: shows what float can hold.
quat FromToDouble(const point3& from, const point3& to) {
  const double ax = from.x, ay = from.y, az = from.z, bx = to.x, by = to.y, bz = to.z;
  const double la = std::sqrt(ax * ax + ay * ay + az * az),
               lb = std::sqrt(bx * bx + by * by + bz * bz);
  const double cx = (ay * bz - az * by) / (la * lb), cy = (az * bx - ax * bz) / (la * lb),
               cz = (ax * by - ay * bx) / (la * lb);
  const double w = 1.0 + (ax * bx + ay * by + az * bz) / (la * lb);
  const double n = std::sqrt(cx * cx + cy * cy + cz * cz + w * w);
  return {static_cast<float>(cx / n), static_cast<float>(cy / n), static_cast<float>(cz / n),
          static_cast<float>(w / n)};
}

// Within a few milliradians of opposite the shortest arc is still well defined and a float
// quaternion can map `from` onto `to` to about 1e-6.
TEST(QuatFromTo, NearlyOpposite) {
  Rng rng(903);
  for (double delta : {1e-2, 3e-3, 1e-3, 1e-4}) {
    float worst = 0.0f;
    for (int i = 0; i < 100; ++i) {
      const point3 f = rng.UnitVector();
      const point3 perp = (f ^ rng.UnitVector()).Normalized();
      if (!(perp.MagSquared() > 0.5f)) continue;
      const point3 t =
          (-f * static_cast<float>(std::cos(delta)) + perp * static_cast<float>(std::sin(delta)))
              .Normalized();
      const quat q = quat::FromTo(f, t);
      ASSERT_TRUE(IsFinite(q));
      worst = std::fmax(worst, (q.Rotate(f) - t).Mag());
      EXPECT_LT((FromToDouble(f, t).Rotate(f) - t).Mag(), 2e-6f);  // control: attainable
    }
    EXPECT_LT(worst, 2e-5f) << "angle pi - " << delta;
  }
}

TEST(Quat, YawPitchRollZXYEqualsMatrix) {
  Rng rng(904);
  for (int i = 0; i < 500; ++i) {
    const float yaw = rng.Angle(), pitch = rng.Angle(), roll = rng.Angle();
    const quat q = quat::YawPitchRollZXY(yaw, pitch, roll);
    EXPECT_NEAR(q.Mag(), 1.0f, 1e-6f);
    EXPECT_LT(MaxAbsDiff(q.ToMatrix(), matrix4::YawPitchRollZXY(yaw, pitch, roll)), 3e-6f) << i;
  }
}

TEST(Quat, ToAxisAngleRoundTrip) {
  Rng rng(905);
  for (int i = 0; i < 1000; ++i) {
    const point3 axis = rng.UnitVector();
    const float t = rng.Uniform(0.05f, kTwoPi - 0.05f);
    point3 a;
    float th = -1.0f;
    quat::AxisAngle(axis, t).ToAxisAngle(a, th);
    // The angle comes back in [0, pi]: beyond pi, the same rotation about the opposite axis.
    const bool flipped = t > kPi;
    EXPECT_NEAR(th, flipped ? kTwoPi - t : t, 2e-5f);
    EXPECT_TRUE(ApproxEqual(a, flipped ? -axis : axis, 2e-5f))
        << axis << " -> " << a << " angle " << t;
    // Negative angles come back as the opposite axis with a positive angle.
    quat::AxisAngle(axis, -t).ToAxisAngle(a, th);
    EXPECT_GE(th, 0.0f);
    EXPECT_LE(th, kPi + 1e-6f);
    EXPECT_TRUE(SameRotation(quat::AxisAngle(a, th), quat::AxisAngle(axis, -t), 2e-5f));
  }
  point3 a;
  float th = -1.0f;
  quat().ToAxisAngle(a, th);
  EXPECT_EQ(th, 0.0f);
  EXPECT_EQ(a, point3::UnitX);
}

// Small rotations are common (per-frame deltas); the axis must stay unit and the angle accurate.
TEST(Quat, ToAxisAngleSmallAngles) {
  Rng rng(906);
  for (float t : {1e-2f, 1e-3f, 1e-4f, 1e-5f}) {
    const point3 axis = rng.UnitVector();
    point3 a;
    float th = -1.0f;
    quat::AxisAngle(axis, t).ToAxisAngle(a, th);
    EXPECT_NEAR(a.Mag(), 1.0f, 1e-5f) << "angle " << t << " axis " << a;
    EXPECT_TRUE(ApproxEqual(a, axis, 1e-4f)) << "angle " << t << ": " << axis << " -> " << a;
    EXPECT_NEAR(th, t, 1e-3f * t) << "angle " << t;
  }
}

// The documented range is [0, 2 pi): -identity (w = -1) is the identity rotation, angle 0.
TEST(Quat, ToAxisAngleMinusIdentityInRange) {
  point3 a;
  float th = -1.0f;
  quat(0, 0, 0, -1).ToAxisAngle(a, th);
  EXPECT_GE(th, 0.0f);
  EXPECT_EQ(th, 0.0f);  // -identity is the identity rotation
  EXPECT_NEAR(a.Mag(), 1.0f, 1e-6f);
}

}  // namespace
}  // namespace gimbal
