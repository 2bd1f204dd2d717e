// The viewer's camera without a window: mouse look and flying, or walking with gravity, jumps,
// steps and the slide move against a collision world (collide/brush_trace.hpp), driven by
// InputFrames (input.hpp). The same frames give the same camera on every run.
#pragma once

#include <vector>

#include "gimbal/collide/brush_trace.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/scene/scene.hpp"
#include "gimbal/view/input.hpp"

namespace gimbal {

// Lengths in the scene's units, times in seconds.
struct MoveSettings {
  float flySpeed = 400.0f;   // per second; Shift 4x, the wheel scales it
  float walkSpeed = 320.0f;  // Shift 2x
  float gravity = 800.0f;
  float jumpSpeed = 270.0f;
  float stepHeight = 18.0f;  // the tallest step walked up without a jump
  // The body is a sphere; the eye sits above its centre, inside it, so that the eye is never in
  // solid space when the body is not.
  float radius = 16.0f;
  float eyeHeight = 12.0f;
  float radiansPerPixel = 0.0022f;  // mouse look

  // Quake III's numbers (units of a level, where a player is 56 tall) for scenes with a
  // collision world; for others the same proportions scaled to the scene's size (a level is
  // about 3,000 units across).
  static MoveSettings ForScene(const Scene& scene);
};

class CameraController {
 public:
  // Starts at `start` (its eye, target and up, exactly, until the first mouse motion), flying.
  CameraController(const Camera& start, const MoveSettings& settings);

  // One frame: look, the wheel, then moving for in.seconds: flying freely, or walking against
  // `world` when Walking() (`world` must then be the one SetWalking was given).
  void Step(const InputFrame& in, const SphereTracer* world);

  // Walking needs a world and a body that is not in solid there; returns whether it walks now.
  bool SetWalking(bool walk, const SphereTracer* world);
  bool Walking() const { return walking_; }
  bool OnGround() const { return onGround_; }

  // The camera: the start camera's field of view and planes, the current eye and view.
  const Camera& Current() const { return camera_; }
  // Walking: the body's centre, eyeHeight below the eye.
  point3 BodyCentre() const {
    return walking_ ? body_ : camera_.eye - point3(0.0f, settings_.eyeHeight, 0.0f);
  }
  const point3& Velocity() const { return velocity_; }
  // The body's centre along the last step, from where it started to where it ended, through
  // each place a sweep stopped it (the slide move's contacts, a step's up and down): each
  // segment is a sweep that found no contact before its end. Empty when flying.
  const std::vector<point3>& Path() const { return path_; }
  float SpeedScale() const { return speedScale_; }

 private:
  void Look(int dx, int dy);
  void Fly(const InputFrame& in);
  void Walk(const InputFrame& in, const SphereTracer& world);
  point3 Forward() const;

  MoveSettings settings_;
  Camera camera_;
  float yaw_ = 0.0f, pitch_ = 0.0f;  // yaw about +y from +z toward +x; pitch up positive
  float speedScale_ = 1.0f;
  bool walking_ = false, onGround_ = false;
  point3 velocity_, body_;  // walking
  std::vector<point3> path_;
};

}  // namespace gimbal
