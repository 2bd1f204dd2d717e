#include "gimbal/view/controller.hpp"

#include <algorithm>
#include <cmath>

namespace gimbal {
namespace {

constexpr float kMaxPitch = 1.55334f;  // 89 degrees
constexpr float kWalkable = 0.7f;      // floors: normals at most about 45 degrees from up

float Held(const InputFrame& in, uint32_t key) { return (in.held & key) ? 1.0f : 0.0f; }

float Horizontal(const point3& d) { return std::sqrt(d.x * d.x + d.z * d.z); }

}  // namespace

MoveSettings MoveSettings::ForScene(const Scene& scene) {
  MoveSettings s;
  if (!scene.collision.Empty()) return s;
  const aabb3 b = scene.Bounds();
  const float size = b.IsEmpty() ? 1.0f : std::max((b.max - b.min).Mag(), 1e-6f);
  const float unit = size / 3000.0f;
  s.flySpeed *= unit;
  s.walkSpeed *= unit;
  s.gravity *= unit;
  s.jumpSpeed *= unit;
  s.stepHeight *= unit;
  s.radius *= unit;
  s.eyeHeight *= unit;
  // A mesh is seen from outside, across its whole size: fly across it in about 4 seconds.
  s.flySpeed = size / 4.0f;
  return s;
}

CameraController::CameraController(const Camera& start, const MoveSettings& settings)
    : settings_(settings), camera_(start) {
  const point3 f = (start.target - start.eye).Normalized();
  yaw_ = std::atan2(f.x, f.z);
  pitch_ = std::asin(std::clamp(f.y, -1.0f, 1.0f));
  pitch_ = std::clamp(pitch_, -kMaxPitch, kMaxPitch);
}

point3 CameraController::Forward() const {
  return {std::cos(pitch_) * std::sin(yaw_), std::sin(pitch_), std::cos(pitch_) * std::cos(yaw_)};
}

void CameraController::Look(int dx, int dy) {
  if (dx == 0 && dy == 0) return;
  yaw_ = std::remainder(yaw_ + float(dx) * settings_.radiansPerPixel, 6.28318531f);
  pitch_ = std::clamp(pitch_ - float(dy) * settings_.radiansPerPixel, -kMaxPitch, kMaxPitch);
  camera_.up = point3(0.0f, 1.0f, 0.0f);
  camera_.target = camera_.eye + Forward();
}

void CameraController::Step(const InputFrame& in, const SphereTracer* world) {
  Look(in.mouseDx, in.mouseDy);
  if (in.wheel != 0)
    speedScale_ = std::clamp(speedScale_ * std::pow(1.25f, float(in.wheel)), 1.0f / 64.0f, 64.0f);
  path_.clear();
  if (walking_ && world) {
    Walk(in, *world);
  } else {
    Fly(in);
  }
}

bool CameraController::SetWalking(bool walk, const SphereTracer* world) {
  if (!walk || !world) {
    walking_ = false;
    onGround_ = false;
    return false;
  }
  const point3 c = camera_.eye - point3(0.0f, settings_.eyeHeight, 0.0f);
  if (world->Sweep(c, c, settings_.radius).startSolid) return walking_ = false;
  walking_ = true;
  body_ = c;
  velocity_ = point3();
  return true;
}

void CameraController::Fly(const InputFrame& in) {
  const point3 f = (camera_.target - camera_.eye).Normalized();
  const point3 up(0.0f, 1.0f, 0.0f);
  const point3 right = (up ^ f).Normalized();
  point3 d = f * (Held(in, kKeyForward) - Held(in, kKeyBack)) +
             right * (Held(in, kKeyRight) - Held(in, kKeyLeft)) +
             up * (Held(in, kKeyUp) - Held(in, kKeyDown));
  if (d.MagSquared() == 0.0f) return;
  const float speed = settings_.flySpeed * speedScale_ * ((in.held & kKeyFast) ? 4.0f : 1.0f);
  const point3 move = d.Normalized() * (speed * in.seconds);
  camera_.eye += move;
  camera_.target += move;
}

void CameraController::Walk(const InputFrame& in, const SphereTracer& world) {
  const float r = settings_.radius, dt = in.seconds;
  const point3 start = BodyCentre();
  // On the ground: a short sweep down finds a walkable floor.
  const float probe = 2.0f * kSweepBackoff + 0.01f * r;
  const SweepHit ground = world.Sweep(start, start - point3(0.0f, probe, 0.0f), r);
  onGround_ = ground.hit && !ground.startSolid && ground.normal.y > kWalkable;

  const point3 f(std::sin(yaw_), 0.0f, std::cos(yaw_));
  const point3 right = (point3(0.0f, 1.0f, 0.0f) ^ f).Normalized();
  point3 wish = f * (Held(in, kKeyForward) - Held(in, kKeyBack)) +
                right * (Held(in, kKeyRight) - Held(in, kKeyLeft));
  if (wish.MagSquared() > 0.0f) wish = wish.Normalized();
  const float speed = settings_.walkSpeed * speedScale_ * ((in.held & kKeyFast) ? 2.0f : 1.0f);
  velocity_.x = wish.x * speed;
  velocity_.z = wish.z * speed;
  if (onGround_) {
    velocity_.y = std::max(velocity_.y, 0.0f);
    if (in.held & kKeyUp) velocity_.y = settings_.jumpSpeed;
  } else {
    velocity_.y -= settings_.gravity * dt;
  }

  SlideStep plain = SlideMove(world, start, velocity_, r, dt);
  point3 end = plain.end;
  point3 velocity = plain.velocity;
  path_.push_back(start);
  path_.insert(path_.end(), plain.hits.begin(), plain.hits.end());
  // Blocked on the ground: try the move again a step up, then come down onto the step (the
  // game's step-slide move). Taken when it gets further and lands on a floor.
  if (onGround_ && velocity_.y <= settings_.jumpSpeed * 0.5f &&
      Horizontal(plain.end - start) < 0.9f * Horizontal(velocity_) * dt) {
    const SweepHit up = world.Sweep(start, start + point3(0.0f, settings_.stepHeight, 0.0f), r);
    if (!up.startSolid) {
      const point3 flat(velocity_.x, 0.0f, velocity_.z);
      const SlideStep raised = SlideMove(world, up.point, flat, r, dt);
      const point3 drop = raised.end - point3(0.0f, settings_.stepHeight + probe, 0.0f);
      const SweepHit down = world.Sweep(raised.end, drop, r);
      if (!raised.startSolid && !down.startSolid && down.hit && down.normal.y > kWalkable &&
          Horizontal(down.point - start) > Horizontal(plain.end - start)) {
        end = down.point;
        velocity = point3(raised.velocity.x, 0.0f, raised.velocity.z);
        path_.resize(1);
        path_.push_back(up.point);
        path_.insert(path_.end(), raised.hits.begin(), raised.hits.end());
        path_.push_back(raised.end);
      }
    }
  }
  // A sphere pushed up by an edge it walks into gains no upward speed from it (the clipped
  // velocity points up the edge): it comes back down onto what it climbed instead of being
  // thrown off it.
  velocity.y = std::min(velocity.y, std::max(velocity_.y, 0.0f));
  path_.push_back(end);
  velocity_ = velocity;
  body_ = end;
  const point3 eye = end + point3(0.0f, settings_.eyeHeight, 0.0f);
  camera_.target += eye - camera_.eye;
  camera_.eye = eye;
}

}  // namespace gimbal
