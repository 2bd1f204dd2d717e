// Where the camera is, shared by every renderer: the world-to-view and projection matrices of a
// frame, the seed's camera made into them, a camera that frames a scene, and the ray through a
// pixel's centre, so that a traced frame and a rasterized one see the same thing.
#pragma once

#include "gimbal/math/matrix4.hpp"
#include "gimbal/math/ray3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

// World-to-view and projection matrices (row vectors, left-handed, depth in [0, 1]).
struct View {
  matrix4 view;
  matrix4 projection;
  float zNear = 0.1f, zFar = 1000.0f;  // for the depth view
};

// The seed's camera as a View for a width x height image (ProjectionHorizontalFov).
View MakeView(const Camera& camera, int width, int height);

// A camera looking at the scene's bounds from the front (-z), slightly above, as close as it can
// while the whole box stays in view; near and far planes hug the box. Used when a scene has no
// camera of its own.
Camera FramingCamera(const Scene& scene, float fovX, int width, int height);

// The world-space ray through the point (x, y) of a width x height image in pixels (y down; a
// pixel's centre is at its index + 0.5), for a `view` whose view matrix is rigid. With a
// perspective projection it starts at the eye and its direction reaches the plane one unit ahead
// of the eye in view space, so t is the view-space depth of the point it reaches (the depth the
// rasterizer interpolates); with an orthographic one it starts on the plane of the eye and runs
// along the view axis, t again the view-space depth. tMin and tMax are the near and far planes.
ray3 CameraRay(const View& view, int width, int height, float x, float y);

}  // namespace gimbal
