// The viewer's camera without a window: flying and looking against hand-computed positions,
// walking with steps and jumps in a crafted world, and walks through a level at random time
// steps that never end in solid space nor pass through a wall.
#include "gimbal/view/controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/collide/mesh_trace.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/scene/primitives.hpp"

namespace gimbal {
namespace {

const std::string kMaps =
    std::string(GIMBAL_DATA_DIR) + "/usr/share/games/openarena/baseoa/pak1-maps.pk3";

Camera Looking(const point3& eye, const point3& target) {
  Camera c;
  c.eye = eye;
  c.target = target;
  return c;
}

InputFrame Frame(float seconds, uint32_t held, int dx = 0, int dy = 0) {
  InputFrame f;
  f.seconds = seconds;
  f.held = held;
  f.mouseDx = dx;
  f.mouseDy = dy;
  return f;
}

TEST(CameraController, StartsExactlyAtTheStartCamera) {
  Camera start = Looking({1.5f, 2.25f, -7.0f}, {0.3f, 0.1f, 0.7f});
  start.up = {0.1f, 1.0f, 0.0f};
  CameraController c(start, MoveSettings{});
  c.Step(Frame(0.02f, 0), nullptr);
  EXPECT_EQ(c.Current().eye, start.eye);
  EXPECT_EQ(c.Current().target, start.target);
  EXPECT_EQ(c.Current().up, start.up);
}

TEST(CameraController, FliesAlongItsAxesAtItsSpeed) {
  MoveSettings s;
  s.flySpeed = 10.0f;
  CameraController c(Looking({0, 0, 0}, {0, 0, 5}), s);  // looking along +z
  c.Step(Frame(0.5f, kKeyForward), nullptr);
  EXPECT_NEAR(c.Current().eye.z, 5.0f, 1e-5f);
  c.Step(Frame(0.5f, kKeyRight), nullptr);  // left-handed: right is +x
  EXPECT_NEAR(c.Current().eye.x, 5.0f, 1e-5f);
  c.Step(Frame(0.25f, kKeyUp | kKeyFast), nullptr);  // Shift: 4x
  EXPECT_NEAR(c.Current().eye.y, 10.0f, 1e-5f);
  c.Step(Frame(1.0f, kKeyForward | kKeyBack), nullptr);  // they cancel
  EXPECT_NEAR(c.Current().eye.z, 5.0f, 1e-5f);
  // Diagonals are not faster.
  const point3 before = c.Current().eye;
  c.Step(Frame(1.0f, kKeyForward | kKeyLeft), nullptr);
  EXPECT_NEAR((c.Current().eye - before).Mag(), 10.0f, 1e-4f);
  // The wheel scales the speed by 1.25 a click.
  InputFrame wheel = Frame(1.0f, kKeyDown);
  wheel.wheel = 2;
  const float y = c.Current().eye.y;
  c.Step(wheel, nullptr);
  EXPECT_NEAR(c.Current().eye.y, y - 10.0f * 1.5625f, 1e-4f);
}

TEST(CameraController, MouseLooksAndClampsThePitch) {
  MoveSettings s;
  s.radiansPerPixel = 0.01f;
  CameraController c(Looking({0, 0, 0}, {0, 0, 1}), s);
  c.Step(Frame(0.01f, 0, 157, 0), nullptr);  // 1.57 rad to the right: looking along +x
  point3 f = (c.Current().target - c.Current().eye).Normalized();
  EXPECT_NEAR(f.x, std::sin(1.57f), 1e-5f);
  EXPECT_NEAR(f.z, std::cos(1.57f), 1e-5f);
  c.Step(Frame(0.01f, 0, 0, -50), nullptr);  // mouse up: look up by 0.5 rad
  f = (c.Current().target - c.Current().eye).Normalized();
  EXPECT_NEAR(f.y, std::sin(0.5f), 1e-5f);
  c.Step(Frame(0.01f, 0, 0, -100000), nullptr);  // no further than 89 degrees
  f = (c.Current().target - c.Current().eye).Normalized();
  EXPECT_NEAR(std::asin(f.y), 1.55334f, 1e-4f);
  EXPECT_EQ(c.Current().up, point3(0, 1, 0));
}

// A floor with its top at y = 0 and two blocks on it along +x: one low enough to step onto
// (10 units), one too high (40 units).
struct Steps {
  Scene scene;
  std::unique_ptr<MeshTracer> world;
  Steps() {
    scene.meshes.push_back(Box({2000.0f, 10.0f, 2000.0f}));
    scene.meshes.push_back(Box({100.0f, 5.0f, 100.0f}));
    scene.meshes.push_back(Box({100.0f, 20.0f, 100.0f}));
    scene.instances.push_back({0, matrix4::Translation({0, -10, 0})});
    scene.instances.push_back({1, matrix4::Translation({200, 5, 0})});
    scene.instances.push_back({2, matrix4::Translation({0, 20, 300})});
    world = std::make_unique<MeshTracer>(BspTree::Build(scene));
  }
};

TEST(CameraController, WalksUpAStepButNotUpAWall) {
  const Steps w;
  const MoveSettings s;
  // Body on the floor (centre at radius + 1), looking along +x, toward the low block.
  const point3 eye(0.0f, s.radius + 1.0f + s.eyeHeight, 0.0f);
  CameraController c(Looking(eye, eye + point3(1, 0, 0)), s);
  ASSERT_TRUE(c.SetWalking(true, w.world.get()));
  for (int i = 0; i < 45; ++i) c.Step(Frame(1.0f / 60.0f, kKeyForward), w.world.get());
  // 0.75 s at 320 units/s: over the block's near edge at x = 100, standing on its top (y = 10).
  EXPECT_GT(c.BodyCentre().x, 180.0f);
  EXPECT_LT(c.BodyCentre().x, 300.0f);
  EXPECT_NEAR(c.BodyCentre().y, 10.0f + s.radius, 1.0f);
  EXPECT_TRUE(c.OnGround());

  // Toward the high block (its near face at z = 200): stopped there.
  CameraController d(Looking(eye, eye + point3(0, 0, 1)), s);
  ASSERT_TRUE(d.SetWalking(true, w.world.get()));
  for (int i = 0; i < 120; ++i) d.Step(Frame(1.0f / 60.0f, kKeyForward), w.world.get());
  EXPECT_LT(d.BodyCentre().z, 200.0f - s.radius + 0.01f);
  EXPECT_GT(d.BodyCentre().z, 200.0f - s.radius - 1.0f);
  EXPECT_NEAR(d.BodyCentre().y, s.radius, 1.0f);
}

TEST(CameraController, JumpsAndFallsBack) {
  const Steps w;
  const MoveSettings s;
  const point3 eye(-500.0f, s.radius + 0.5f + s.eyeHeight, -500.0f);
  CameraController c(Looking(eye, eye + point3(0, 0, 1)), s);
  ASSERT_TRUE(c.SetWalking(true, w.world.get()));
  for (int i = 0; i < 30; ++i) c.Step(Frame(1.0f / 60.0f, 0), w.world.get());  // settle
  ASSERT_TRUE(c.OnGround());
  EXPECT_NEAR(c.BodyCentre().y, s.radius, 0.5f);
  float top = 0.0f;
  c.Step(Frame(1.0f / 60.0f, kKeyUp), w.world.get());
  for (int i = 0; i < 90; ++i) {
    c.Step(Frame(1.0f / 60.0f, 0), w.world.get());
    top = std::max(top, c.BodyCentre().y);
  }
  // v^2 / 2g = 270^2 / 1600 = 45.6 units above the start, then back on the floor.
  EXPECT_NEAR(top - s.radius, 45.6f, 3.0f);
  EXPECT_NEAR(c.BodyCentre().y, s.radius, 1.0f);
  EXPECT_TRUE(c.OnGround());
}

TEST(CameraController, RefusesToWalkInsideSolid) {
  const Steps w;
  const MoveSettings s;
  const point3 inside(0.0f, -5.0f + s.eyeHeight, 0.0f);  // the body's centre in the floor
  CameraController c(Looking(inside, inside + point3(0, 0, 1)), s);
  EXPECT_FALSE(c.SetWalking(true, w.world.get()));
  EXPECT_FALSE(c.Walking());
  EXPECT_FALSE(c.SetWalking(true, nullptr));
}

// Random walks through a level: random keys, mouse and time steps (down to 1/240 s and up to
// a quarter second, the speed scaled up to 64x by the wheel): the body is never in solid and
// never crosses a wall between two frames.
TEST(CameraController, LevelWalksNeverEndInSolidNorCrossWalls) {
  if (!std::filesystem::exists(kMaps)) GTEST_SKIP() << "no data (scripts/fetch-data)";
  SceneLoadOptions o;
  o.quake3.loadTextures = false;
  const Scene level = LoadScene(kMaps + ":maps/ctf_inyard.bsp", o);
  ASSERT_FALSE(level.cameras.empty());
  const BrushTracer world(level);
  const MoveSettings s = MoveSettings::ForScene(level);
  EXPECT_EQ(s.radius, 16.0f);  // Quake III's units
  std::mt19937 rng(11);
  int frames = 0, grounded = 0;
  for (int walk = 0; walk < 4; ++walk) {
    CameraController c(level.cameras.front(), s);
    ASSERT_TRUE(c.SetWalking(true, &world)) << "the spawn point is in solid";
    for (int i = 0; i < 600; ++i) {
      InputFrame f = Frame(std::uniform_real_distribution<float>(1.0f / 240.0f, 0.25f)(rng),
                           uint32_t(rng() & 0x7Fu), int(rng() % 41) - 20, int(rng() % 11) - 5);
      if (rng() % 50 == 0) f.wheel = int(rng() % 5) - 1;
      const point3 before = c.BodyCentre();
      c.Step(f, &world);
      const point3 after = c.BodyCentre();
      ASSERT_FALSE(world.Sweep(after, after, s.radius).startSolid)
          << "walk " << walk << " frame " << i;
      // The path the body took crosses no wall, and starts and ends where the body was.
      const std::vector<point3>& path = c.Path();
      ASSERT_GE(path.size(), 2u);
      ASSERT_EQ(path.front(), before);
      ASSERT_EQ(path.back(), after);
      for (size_t k = 0; k + 1 < path.size(); ++k)
        ASSERT_FALSE(world.Sweep(path[k], path[k + 1], 0.0f).hit)
            << "walk " << walk << " frame " << i << " segment " << k;
      ++frames;
      grounded += c.OnGround();
    }
  }
  EXPECT_GT(grounded, frames / 4);  // it does walk on floors
}

}  // namespace
}  // namespace gimbal
