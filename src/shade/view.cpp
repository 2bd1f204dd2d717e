#include "gimbal/shade/view.hpp"

#include <algorithm>
#include <cmath>

namespace gimbal {

View MakeView(const Camera& camera, int width, int height) {
  View v;
  v.view = matrix4::CameraLookAt(camera.eye, camera.target, camera.up);
  v.projection = matrix4::ProjectionHorizontalFov(camera.fovX, float(width), float(height),
                                                  camera.zNear, camera.zFar);
  v.zNear = camera.zNear;
  v.zFar = camera.zFar;
  return v;
}

Camera FramingCamera(const Scene& scene, float fovX, int width, int height) {
  const aabb3 b = scene.Bounds();
  Camera c;
  c.fovX = fovX;
  if (b.IsEmpty()) return c;
  const point3 centre = (b.min + b.max) * 0.5f;
  const point3 half = (b.max - b.min) * 0.5f;
  const float radius = std::max(half.Mag(), 1e-3f);
  const float tanX = std::tan(0.5f * fovX);
  const float tanY = tanX * float(height) / float(width);
  // The box's front face must fit both ways; its depth adds to the distance.
  const float distance = std::max(half.x / tanX, half.y / tanY) * 1.08f + half.z + 1e-3f * radius;
  const point3 dir = point3(0.0f, 0.2f, -1.0f).Normalized();
  c.target = centre;
  c.eye = centre + dir * distance;
  c.zNear = std::max(distance - radius * 1.5f, distance * 1e-3f);
  c.zFar = distance + radius * 1.5f;
  return c;
}

ray3 CameraRay(const View& view, int width, int height, float x, float y) {
  // The pixel in normalized device coordinates, then in view space on the plane z = 1
  // (perspective) or z = 0 (orthographic): the projection's scales and offsets undone.
  const matrix4& p = view.projection;
  const float ndcX = 2.0f * x / float(width) - 1.0f;
  const float ndcY = 1.0f - 2.0f * y / float(height);
  const bool perspective = p._34 != 0.0f;
  const matrix4 toWorld = matrix4::Inverse(view.view);
  if (perspective) {
    const point3 dir((ndcX - p._31) / p._11, (ndcY - p._32) / p._22, 1.0f);
    return ray3(toWorld.GetLoc(), TransformVector(dir, toWorld), view.zNear, view.zFar);
  }
  const point3 origin((ndcX - p._41) / p._11, (ndcY - p._42) / p._22, 0.0f);
  return ray3(TransformPoint(origin, toWorld), TransformVector(point3(0, 0, 1), toWorld),
              view.zNear, view.zFar);
}

}  // namespace gimbal
