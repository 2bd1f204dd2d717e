// Direct3D 9 lighting: each light type and each material term against values worked out by
// hand (in double precision) from the formulas in REFERENCE.md.
#include "gimbal/shade/lighting.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace gimbal {
namespace {

constexpr float kTol = 1e-5f;

SurfaceColors Matte(const color4& diffuse) {
  SurfaceColors s;
  s.diffuse = diffuse;
  s.ambient = color4(0, 0, 0, 1);
  s.specular = color4(0, 0, 0, 1);
  s.emissive = color4(0, 0, 0, 1);
  return s;
}

LightRig RigOf(const Light& l, const color4& ambient = color4(0, 0, 0, 1),
               const LightingOptions& o = {}) {
  return LightRig::Prepare(std::span<const Light>(&l, 1), ambient, matrix4::Identity, o);
}

void ExpectColor(const color3& c, double r, double g, double b) {
  EXPECT_NEAR(c.r, r, kTol);
  EXPECT_NEAR(c.g, g, kTol);
  EXPECT_NEAR(c.b, b, kTol);
}

TEST(Lighting, DirectionalDiffuseIsLambert) {
  Light l;
  l.type = LightType::Directional;
  l.direction = point3(0, -1, 1);  // travelling down and forward: comes from above and behind
  l.diffuse = color4(1.0f, 0.5f, 0.25f, 1);
  const LightRig rig = RigOf(l);
  const LitColor c =
      LightPoint(rig, Matte(color4(0.8f, 0.6f, 0.4f, 0.5f)), point3(0, 0, 5), point3(0, 1, 0));
  const double nDotL = 1.0 / std::sqrt(2.0);  // N = +y, L = (0, 1, -1) / sqrt 2
  ExpectColor(c.diffuse.Rgb(), 0.8 * 1.0 * nDotL, 0.6 * 0.5 * nDotL, 0.4 * 0.25 * nDotL);
  EXPECT_FLOAT_EQ(c.diffuse.a, 0.5f);  // the material's diffuse alpha
  ExpectColor(c.specular, 0, 0, 0);
}

TEST(Lighting, BackFacingGetsNoDiffuseOrSpecularButKeepsAmbient) {
  Light l;
  l.direction = point3(0, 1, 0);  // travelling up: lights faces that point down
  l.ambient = color4(0.25f, 0.25f, 0.25f, 1);
  SurfaceColors s = Matte(color4(1, 1, 1, 1));
  s.ambient = color4(0.5f, 1.0f, 1.0f, 1);
  s.specular = color4(1, 1, 1, 1);
  s.power = 10.0f;
  const LitColor c =
      LightPoint(RigOf(l, color4(0.1f, 0.2f, 0.3f, 1)), s, point3(0, 0, 5), point3(0, 1, 0));
  // Ambient = Ca * (Ga + La): (0.5 * 0.35, 1 * 0.45, 1 * 0.55).
  ExpectColor(c.diffuse.Rgb(), 0.5 * 0.35, 0.45, 0.55);
  ExpectColor(c.specular, 0, 0, 0);
}

TEST(Lighting, EmissiveAndGlobalAmbientAddAndTheSumClamps) {
  Light l;
  l.direction = point3(0, 0, 1);  // straight at a surface facing the viewer (-z)
  l.diffuse = color4(1, 1, 1, 1);
  SurfaceColors s = Matte(color4(0.5f, 0.5f, 0.5f, 1));
  s.emissive = color4(0.25f, 0.75f, 0.0f, 1);
  s.ambient = color4(1, 1, 1, 1);
  const LitColor c =
      LightPoint(RigOf(l, color4(0.1f, 0.1f, 0.1f, 1)), s, point3(0, 0, 5), point3(0, 0, -1));
  // E + Ca * Ga + Cd * Ld * 1 = (0.25 + 0.1 + 0.5, 0.75 + 0.1 + 0.5 -> 1, 0.1 + 0.5).
  ExpectColor(c.diffuse.Rgb(), 0.85, 1.0, 0.6);
}

TEST(Lighting, PointLightAttenuationAndRange) {
  Light l;
  l.type = LightType::Point;
  l.position = point3(0, 3, 4);  // 5 units from the origin
  l.diffuse = color4(1, 1, 1, 1);
  l.attenuation0 = 0.5f;
  l.attenuation1 = 0.1f;
  l.attenuation2 = 0.02f;
  l.range = 10.0f;
  const SurfaceColors s = Matte(color4(1, 1, 1, 1));
  const LitColor c = LightPoint(RigOf(l), s, point3(0, 0, 0), point3(0, 1, 0));
  const double atten = 1.0 / (0.5 + 0.1 * 5 + 0.02 * 25);
  const double nDotL = 3.0 / 5.0;
  ExpectColor(c.diffuse.Rgb(), atten * nDotL, atten * nDotL, atten * nDotL);

  l.range = 4.99f;  // just short of the point: nothing at all, not even the light's ambient
  l.ambient = color4(1, 1, 1, 1);
  SurfaceColors s2 = s;
  s2.ambient = color4(1, 1, 1, 1);
  const LitColor out = LightPoint(RigOf(l), s2, point3(0, 0, 0), point3(0, 1, 0));
  ExpectColor(out.diffuse.Rgb(), 0, 0, 0);
}

TEST(Lighting, SpotConeInnerOuterAndFalloff) {
  Light l;
  l.type = LightType::Spot;
  l.position = point3(0, 10, 0);
  l.direction = point3(0, -1, 0);
  l.diffuse = color4(1, 1, 1, 1);
  l.theta = 0.4f;  // full inner cone angle
  l.phi = 0.8f;    // full outer cone angle
  l.falloff = 2.0f;
  const SurfaceColors s = Matte(color4(1, 1, 1, 1));
  const point3 up(0, 1, 0);
  auto litAtAngle = [&](double angle) {
    const point3 p(float(10.0 * std::tan(angle)), 0.0f, 0.0f);
    return LightPoint(RigOf(l), s, p, up).diffuse.r;
  };
  // Inside the inner cone: full (N . L = cos angle).
  EXPECT_NEAR(litAtAngle(0.1), std::cos(0.1), kTol);
  // Between: ((rho - cos(phi/2)) / (cos(theta/2) - cos(phi/2)))^falloff * N . L, rho = cos angle.
  const double a = 0.3;
  const double t = (std::cos(a) - std::cos(0.4)) / (std::cos(0.2) - std::cos(0.4));
  EXPECT_NEAR(litAtAngle(a), t * t * std::cos(a), kTol);
  // Outside the outer cone: nothing.
  EXPECT_EQ(litAtAngle(0.45), 0.0f);
}

TEST(Lighting, SpecularWithLocalViewerUsesTheHalfwayVector) {
  Light l;
  l.direction = point3(1, -1, 0);  // toward the light: (-1, 1, 0) / sqrt 2
  l.diffuse = color4(0, 0, 0, 1);
  l.specular = color4(1, 0.5f, 1, 1);
  SurfaceColors s = Matte(color4(0, 0, 0, 1));
  s.specular = color4(0.5f, 1, 1, 1);
  s.power = 8.0f;
  const point3 p(0, 0, 4);  // the eye at the origin: toward the eye is (0, 0, -1)
  const point3 n = point3(-1, 1, -1).Normalized();
  const LitColor c = LightPoint(RigOf(l), s, p, n);
  // H = normalize((0, 0, -1) + (-1, 1, 0) / sqrt 2).
  const double r2 = 1.0 / std::sqrt(2.0);
  const double hx = -r2, hy = r2, hz = -1.0;
  const double hl = std::sqrt(hx * hx + hy * hy + hz * hz);
  const double nDotH = (-hx + hy - hz) / (std::sqrt(3.0) * hl);
  const double spec = std::pow(nDotH, 8.0);
  ExpectColor(c.specular, 0.5 * spec, 0.5 * spec, spec);

  // Without the local viewer the view vector is the camera axis, the same here at x = y = 0 ...
  LightingOptions distant;
  distant.localViewer = false;
  const LitColor d = LightPoint(RigOf(l, color4(0, 0, 0, 1), distant), s, p, n);
  ExpectColor(d.specular, 0.5 * spec, 0.5 * spec, spec);
  // ... and differs off the axis, where the local viewer sees the highlight move.
  const point3 q(3, 0, 4);
  const LitColor lq = LightPoint(RigOf(l), s, q, n);
  const LitColor dq = LightPoint(RigOf(l, color4(0, 0, 0, 1), distant), s, q, n);
  EXPECT_NEAR(dq.specular.b, spec, kTol);
  EXPECT_GT(std::fabs(lq.specular.b - dq.specular.b), 0.01f);

  // Specular off: none.
  LightingOptions off;
  off.specular = false;
  EXPECT_EQ(LightPoint(RigOf(l, color4(0, 0, 0, 1), off), s, p, n).specular.b, 0.0f);
}

TEST(Lighting, LightsAreTakenIntoViewSpace) {
  // A point light at world (0, 0, 10) seen by a camera at (0, 0, 20) looking back at the origin.
  Light l;
  l.type = LightType::Point;
  l.position = point3(0, 0, 10);
  const matrix4 view = matrix4::CameraLookAt(point3(0, 0, 20), point3(0, 0, 0), point3(0, 1, 0));
  const LightRig rig =
      LightRig::Prepare(std::span<const Light>(&l, 1), color4(0, 0, 0, 1), view, {});
  ASSERT_EQ(rig.lights.size(), 1u);
  EXPECT_NEAR(rig.lights[0].position.x, 0.0f, kTol);
  EXPECT_NEAR(rig.lights[0].position.z, 10.0f, kTol);  // 10 units in front of the camera
  Light d;
  d.direction = point3(0, 0, -1);  // travelling the way the camera looks
  const LightRig dr =
      LightRig::Prepare(std::span<const Light>(&d, 1), color4(0, 0, 0, 1), view, {});
  EXPECT_NEAR(dr.lights[0].toLight.z, -1.0f, kTol);  // toward the light = toward the eye
}

TEST(Lighting, ZeroNormalAndZeroDistanceStayFinite) {
  Light l;
  l.type = LightType::Point;
  l.position = point3(1, 2, 3);
  SurfaceColors s = Matte(color4(1, 1, 1, 1));
  s.specular = color4(1, 1, 1, 1);
  s.power = 4.0f;
  const LightRig rig = RigOf(l);
  for (const LitColor& c : {LightPoint(rig, s, point3(1, 2, 3), point3(0, 1, 0)),
                            LightPoint(rig, s, point3(0, 0, 0), point3(0, 0, 0))}) {
    EXPECT_TRUE(std::isfinite(c.diffuse.r) && std::isfinite(c.specular.r));
  }
}

}  // namespace
}  // namespace gimbal
