#include "gimbal/scene/scene.hpp"

#include <gtest/gtest.h>

namespace gimbal {
namespace {

TEST(Texture, MipChainHalvesDownToOneTexelWithBoxFilter) {
  Texture t;
  t.levels.push_back({4, 2, {}});
  // Left 2x2 block: channels 0 and 255 alternating; right block constant 100.
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x)
      t.levels[0].texels.push_back(x < 2 ? ((x + y) % 2 ? 0xFFFFFFFFu : 0x00000000u) : 0x64646464u);
  t.BuildMips();
  ASSERT_EQ(t.levels.size(), 3u);
  EXPECT_EQ(t.levels[1].width, 2);
  EXPECT_EQ(t.levels[1].height, 1);
  EXPECT_EQ(t.levels[1].texels[0], 0x80808080u);  // (0 + 255 + 255 + 0 + 2) / 4 = 128
  EXPECT_EQ(t.levels[1].texels[1], 0x64646464u);
  EXPECT_EQ(t.levels[2].width, 1);
  EXPECT_EQ(t.levels[2].texels[0], 0x72727272u);  // (128 + 128 + 100 + 100 + 2) / 4 = 114
}

TEST(Scene, CountsAndBoundsFollowInstances) {
  Scene s;
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.indices = {0, 1, 2};
  s.meshes.push_back(m);
  s.instances.push_back({0, matrix4()});
  s.instances.push_back({0, matrix4::Translation({10, 0, 0})});
  s.instances.push_back({5, matrix4()});  // dangling mesh index: ignored, not a crash
  EXPECT_EQ(s.VertexCount(), 3u);
  EXPECT_EQ(s.TriangleCount(), 2u);
  const aabb3 b = s.Bounds();
  EXPECT_EQ(b.min, point3(0, 0, 0));
  EXPECT_EQ(b.max, point3(11, 1, 0));
}

TEST(Scene, AppendReindexesAndPlacesTheOtherScene) {
  Scene a;
  a.materials.resize(2);
  a.textures.resize(3);
  a.meshes.resize(1);
  a.instances.push_back({0, matrix4()});
  Scene b;
  Material m;
  m.diffuseTexture = 0;
  m.lightmap = -1;
  b.materials.push_back(m);
  b.textures.resize(1);
  Mesh mesh;
  mesh.ranges.push_back({0, 3, 0});
  b.meshes.push_back(mesh);
  b.instances.push_back({0, matrix4::Translation({1, 0, 0})});
  Light l;
  l.position = {0, 0, 1};
  l.direction = {0, 0, 1};
  b.lights.push_back(l);
  a.Append(std::move(b), matrix4::YRot(kHalfPi));
  ASSERT_EQ(a.materials.size(), 3u);
  EXPECT_EQ(a.materials[2].diffuseTexture, 3);  // after a's three textures
  EXPECT_EQ(a.materials[2].lightmap, -1);       // "none" stays none
  ASSERT_EQ(a.meshes.size(), 2u);
  EXPECT_EQ(a.meshes[1].ranges[0].material, 2);
  ASSERT_EQ(a.instances.size(), 2u);
  EXPECT_EQ(a.instances[1].mesh, 1);
  // Its own transform first, then the placement: (1, 0, 0) turned 90 degrees about y.
  EXPECT_TRUE(ApproxEqual(point3() * a.instances[1].world, point3(0, 0, -1), 1e-6f));
  ASSERT_EQ(a.lights.size(), 1u);
  EXPECT_TRUE(ApproxEqual(a.lights[0].position, point3(1, 0, 0), 1e-6f));
  EXPECT_TRUE(ApproxEqual(a.lights[0].direction, point3(1, 0, 0), 1e-6f));
}

TEST(Scene, WorldTrianglesFollowInstancesInOrder) {
  Scene s;
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.indices = {0, 1, 2, 0, 2, 3};
  s.meshes.push_back(m);
  s.instances.push_back({0, matrix4::Identity});
  s.instances.push_back({5, matrix4::Identity});  // no such mesh: skipped, as TriangleCount does
  s.instances.push_back({0, matrix4::Translation({10, 0, 0})});
  const std::vector<triangle3> t = s.WorldTriangles();
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t.size(), s.TriangleCount());
  EXPECT_EQ(t[1].c, point3(0, 0, 1));
  EXPECT_EQ(t[2].a, point3(10, 0, 0));
  EXPECT_EQ(t[3].c, point3(10, 0, 1));
}

}  // namespace
}  // namespace gimbal
