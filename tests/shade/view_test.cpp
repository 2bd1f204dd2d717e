// The view: the ray through a pixel's centre lands on that pixel when the rasterizer's matrices
// project it, at a view-space depth equal to its t, for perspective and orthographic views.
#include "gimbal/shade/view.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace gimbal {
namespace {

// Where the rasterizer puts a world point: pixels (x, y) and the view-space depth.
struct Projected {
  double x, y, depth;
};
Projected Project(const View& v, int width, int height, const point3& world) {
  const point4 clip = point4(world, 1.0f) * (v.view * v.projection);
  const point3 inView = world * v.view;
  const double ndcX = double(clip.x) / double(clip.w), ndcY = double(clip.y) / double(clip.w);
  return {(ndcX + 1.0) * 0.5 * width, (1.0 - ndcY) * 0.5 * height, double(inView.z)};
}

TEST(View, CameraRayThroughAPixelCentreLandsOnIt) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> pos(-50.0f, 50.0f), unit(0.0f, 1.0f);
  int checked = 0;
  for (int i = 0; i < 500; ++i) {
    Camera cam;
    cam.eye = point3(pos(rng), pos(rng), pos(rng));
    cam.target = cam.eye + point3(pos(rng), pos(rng), pos(rng));
    if ((cam.target - cam.eye).Mag() < 1.0f) continue;
    cam.fovX = (20.0f + 120.0f * unit(rng)) * std::numbers::pi_v<float> / 180.0f;
    cam.zNear = 0.1f + unit(rng);
    cam.zFar = cam.zNear + 10.0f + 500.0f * unit(rng);
    const int width = 64 + int(1900 * unit(rng)), height = 64 + int(1000 * unit(rng));
    const View v = MakeView(cam, width, height);
    const float px = std::floor(unit(rng) * float(width)) + 0.5f;
    const float py = std::floor(unit(rng) * float(height)) + 0.5f;
    const ray3 r = CameraRay(v, width, height, px, py);
    EXPECT_NEAR(double(r.origin.x), double(cam.eye.x), 1e-4);
    EXPECT_NEAR(double(r.origin.y), double(cam.eye.y), 1e-4);
    EXPECT_NEAR(double(r.origin.z), double(cam.eye.z), 1e-4);
    EXPECT_FLOAT_EQ(r.tMin, cam.zNear);
    EXPECT_FLOAT_EQ(r.tMax, cam.zFar);
    // The direction in view space, in double: where the projection puts it, and its depth (the
    // eye is the view's origin, checked above, so a point at t is the eye plus t times it).
    const matrix4& m = v.view;
    const double dx = double(r.dir.x), dy = double(r.dir.y), dz = double(r.dir.z);
    const double vx = dx * m._11 + dy * m._21 + dz * m._31;
    const double vy = dx * m._12 + dy * m._22 + dz * m._32;
    const double vz = dx * m._13 + dy * m._23 + dz * m._33;
    const matrix4& proj = v.projection;
    const double ndcX = vx / vz * proj._11 + proj._31, ndcY = vy / vz * proj._22 + proj._32;
    ASSERT_NEAR((ndcX + 1.0) * 0.5 * width, double(px), 1e-3) << "camera " << i;
    ASSERT_NEAR((1.0 - ndcY) * 0.5 * height, double(py), 1e-3) << "camera " << i;
    ASSERT_NEAR(vz, 1.0, 1e-5) << "camera " << i;  // t is the view-space depth
    // And a point along it, through the rasterizer's own matrices, at a distance where float
    // positions are fine enough.
    const Projected p = Project(v, width, height, r.At(cam.zFar));
    EXPECT_NEAR(p.x, double(px), 0.01);
    EXPECT_NEAR(p.y, double(py), 0.01);
    EXPECT_NEAR(p.depth, double(cam.zFar), 1e-4 * double(cam.zFar));
    ++checked;
  }
  EXPECT_GT(checked, 400);
}

TEST(View, CameraRayOfAnOrthographicViewRunsAlongTheViewAxis) {
  View v;
  v.view = matrix4::CameraLookAt(point3(3, 4, -10), point3(3, 4, 0), point3(0, 1, 0));
  v.projection = matrix4::OrthoLH(8.0f, 4.5f, 1.0f, 50.0f);
  v.zNear = 1.0f;
  v.zFar = 50.0f;
  constexpr int kW = 320, kH = 180;
  for (float px : {0.5f, 100.5f, 319.5f}) {
    for (float py : {0.5f, 90.5f, 179.5f}) {
      const ray3 r = CameraRay(v, kW, kH, px, py);
      EXPECT_NEAR(double(r.dir.x), 0.0, 1e-6);
      EXPECT_NEAR(double(r.dir.y), 0.0, 1e-6);
      EXPECT_NEAR(double(r.dir.z), 1.0, 1e-6);
      EXPECT_NEAR(double(r.origin.z), -10.0, 1e-5);  // on the plane of the eye
      for (float t : {1.0f, 20.0f, 50.0f}) {
        const Projected p = Project(v, kW, kH, r.At(t));
        EXPECT_NEAR(p.x, double(px), 1e-3);
        EXPECT_NEAR(p.y, double(py), 1e-3);
        EXPECT_NEAR(p.depth, double(t), 1e-4);
      }
    }
  }
  // The image's centre looks straight at the target.
  const ray3 c = CameraRay(v, kW, kH, 160.0f, 90.0f);
  EXPECT_NEAR(double(c.origin.x), 3.0, 1e-5);
  EXPECT_NEAR(double(c.origin.y), 4.0, 1e-5);
}

}  // namespace
}  // namespace gimbal
