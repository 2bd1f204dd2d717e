#include "gimbal/scene/builtin.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "gimbal/core/error.hpp"
#include "gimbal/math/scalar.hpp"

namespace gimbal {
namespace {

bool IsUnit(const point3& v) { return std::fabs(v.Mag() - 1.0f) < 1e-5f; }

// What every built-in scene promises: something to look at, a light, a camera, and indices that
// all resolve.
void ExpectValidScene(const Scene& s) {
  EXPECT_FALSE(s.cameras.empty());
  EXPECT_FALSE(s.lights.empty());
  EXPECT_FALSE(s.materials.empty());
  EXPECT_FALSE(s.instances.empty());
  EXPECT_EQ(s.meshes.size(), s.instances.size());  // one mesh per object
  for (const Mesh& m : s.meshes) {
    SCOPED_TRACE(m.name);
    EXPECT_EQ(m.indices.size() % 3, 0u);
    EXPECT_GT(m.indices.size(), 0u);
    EXPECT_EQ(m.normals.size(), m.positions.size());
    EXPECT_EQ(m.uv0.size(), m.positions.size());
    for (uint32_t i : m.indices) ASSERT_LT(i, m.positions.size());
    ASSERT_FALSE(m.ranges.empty());
    uint32_t covered = 0;
    for (const MeshRange& r : m.ranges) {
      EXPECT_EQ(r.firstIndex, covered);
      covered += r.indexCount;
      EXPECT_GE(r.material, 0);
      EXPECT_LT(r.material, static_cast<int>(s.materials.size()));
    }
    EXPECT_EQ(covered, m.indices.size());
  }
  for (const Instance& inst : s.instances) {
    EXPECT_GE(inst.mesh, 0);
    EXPECT_LT(inst.mesh, static_cast<int>(s.meshes.size()));
    EXPECT_TRUE(IsFinite(inst.world));
  }
  for (const Light& l : s.lights) {
    if (l.type != LightType::Point) {
      EXPECT_TRUE(IsUnit(l.direction)) << l.direction;
    }
    EXPECT_TRUE(IsFinite(l.position));
    EXPECT_GT(l.range, 0.0f);
  }
  for (const Camera& c : s.cameras) {
    EXPECT_GT(c.fovX, 0.0f);
    EXPECT_LT(c.fovX, kPi);
    EXPECT_GT(Distance(c.eye, c.target), 0.0f);
    EXPECT_GT(c.zNear, 0.0f);
    EXPECT_LT(c.zNear, c.zFar);
  }
  const aabb3 b = s.Bounds();
  EXPECT_TRUE(IsFinite(b.min) && IsFinite(b.max));
  EXPECT_FALSE(b.IsEmpty());
  EXPECT_GT(b.Extent().x, 0.0f);
  EXPECT_GT(b.Extent().y, 0.0f);
  EXPECT_GT(b.Extent().z, 0.0f);
}

// p in normalized device coordinates of the scene's first camera on a square viewport.
point3 ToNdc(const Camera& c, const point3& p) {
  const matrix4 viewProj = matrix4::CameraLookAt(c.eye, c.target, c.up) *
                           matrix4::ProjectionHorizontalFov(c.fovX, 1.0f, 1.0f, c.zNear, c.zFar);
  return TransformCoord(p, viewProj);
}

aabb3 InstanceBounds(const Scene& s, const Instance& inst) {
  aabb3 b;
  for (const point3& p : s.meshes[inst.mesh].positions) b.Expand(p * inst.world);
  return b;
}

const Material& MaterialOf(const Scene& s, const Instance& inst) {
  return s.materials[s.meshes[inst.mesh].ranges[0].material];
}

int CountLights(const Scene& s, LightType type) {
  return static_cast<int>(std::count_if(s.lights.begin(), s.lights.end(),
                                        [&](const Light& l) { return l.type == type; }));
}

TEST(Builtin, NamesAreListedInOrder) {
  EXPECT_EQ(BuiltinSceneNames(), (std::vector<std::string>{"showcase", "cornell", "cube"}));
}

TEST(Builtin, EveryNamedSceneBuildsAndIsValid) {
  for (const std::string& name : BuiltinSceneNames()) {
    SCOPED_TRACE(name);
    ExpectValidScene(MakeBuiltinScene(name));
  }
}

TEST(Builtin, ShowcaseHasEveryLightTypeAndFramedObjects) {
  const Scene s = MakeBuiltinScene("showcase");
  EXPECT_EQ(CountLights(s, LightType::Directional), 1);
  EXPECT_EQ(CountLights(s, LightType::Point), 1);
  EXPECT_EQ(CountLights(s, LightType::Spot), 1);
  for (const Light& l : s.lights) {
    if (l.type == LightType::Point) {
      EXPECT_GT(l.attenuation1 + l.attenuation2, 0.0f);
    }
    if (l.type == LightType::Spot) {
      EXPECT_GT(l.theta, 0.0f);
      EXPECT_LT(l.theta, l.phi);
      EXPECT_LT(l.phi, kPi);
      EXPECT_GT(l.falloff, 0.0f);
    }
  }
  EXPECT_GT(s.ambient.r + s.ambient.g + s.ambient.b, 0.0f);
  ASSERT_EQ(s.instances.size(), 7u);  // the floor, five primitives and the teapot

  // Distinct diffuse colours, some of them specular with a power.
  int specular = 0;
  for (size_t i = 0; i < s.materials.size(); ++i) {
    const Material& m = s.materials[i];
    if (m.specular.r + m.specular.g + m.specular.b > 0.0f && m.power > 0.0f) ++specular;
    for (size_t j = 0; j < i; ++j) {
      const color4& d = s.materials[j].diffuse;
      EXPECT_FALSE(d.r == m.diffuse.r && d.g == m.diffuse.g && d.b == m.diffuse.b) << i << j;
    }
  }
  EXPECT_GE(specular, 2);

  ASSERT_EQ(s.cameras.size(), 1u);
  const Camera& cam = s.cameras[0];
  EXPECT_NEAR(cam.fovX, DegToRad(60.0f), 1e-6f);
  EXPECT_GT(cam.eye.y, cam.target.y);  // looking down ...
  const point3 view = (cam.target - cam.eye).Normalized();
  EXPECT_GT(view.y, -0.5f);  // ... slightly
  // Every object sits on or above the floor (y = 0) and its centre is in view.
  for (size_t i = 1; i < s.instances.size(); ++i) {
    const aabb3 b = InstanceBounds(s, s.instances[i]);
    EXPECT_GE(b.min.y, -1e-5f) << s.meshes[s.instances[i].mesh].name;
    const point3 ndc = ToNdc(cam, b.Center());
    EXPECT_LT(std::fabs(ndc.x), 0.9f) << s.meshes[s.instances[i].mesh].name;
    EXPECT_LT(std::fabs(ndc.y), 0.9f) << s.meshes[s.instances[i].mesh].name;
    EXPECT_GT(ndc.z, 0.0f);
    EXPECT_LT(ndc.z, 1.0f);
  }
}

TEST(Builtin, ShowcaseObjectsStandApartAndTheTeapotIsOneOfThem) {
  const Scene s = MakeBuiltinScene("showcase");
  std::vector<aabb3> boxes;
  std::vector<std::string> names;
  for (size_t i = 1; i < s.instances.size(); ++i) {  // all but the floor
    boxes.push_back(InstanceBounds(s, s.instances[i]));
    names.push_back(s.meshes[s.instances[i].mesh].name);
  }
  EXPECT_EQ(names,
            (std::vector<std::string>{"sphere", "box", "torus", "cylinder", "cone", "teapot"}));
  // World bounding boxes do not even touch, so neither do the objects.
  for (size_t i = 0; i < boxes.size(); ++i)
    for (size_t j = 0; j < i; ++j) {
      const aabb3 &a = boxes[i], &b = boxes[j];
      const bool apart = a.max.x < b.min.x || b.max.x < a.min.x || a.max.y < b.min.y ||
                         b.max.y < a.min.y || a.max.z < b.min.z || b.max.z < a.min.z;
      EXPECT_TRUE(apart) << names[i] << " and " << names[j];
    }
  const Instance& teapot = s.instances.back();
  const Mesh& m = s.meshes[teapot.mesh];
  EXPECT_EQ(m.TriangleCount(), 4032u);  // Teapot's default tessellation, 8
  EXPECT_NEAR(boxes.back().min.y, 0.0f, 1e-5f);
  EXPECT_NEAR(boxes.back().Extent().y, 1.2f, 1e-5f);
  EXPECT_GT(MaterialOf(s, teapot).power, 0.0f);
  const aabb3 floor = InstanceBounds(s, s.instances[0]);
  for (const aabb3& b : boxes)
    EXPECT_TRUE(floor.Contains({b.min.x, 0.0f, b.min.z}) &&
                floor.Contains({b.max.x, 0.0f, b.max.z}));
}

TEST(Builtin, CornellWallsFaceInward) {
  const Scene s = MakeBuiltinScene("cornell");
  ASSERT_EQ(s.instances.size(), 8u);  // 5 walls, 2 boxes, the light quad
  const point3 centre(0.0f, 2.775f, 2.775f);
  int walls = 0;
  for (const Instance& inst : s.instances) {
    const Mesh& m = s.meshes[inst.mesh];
    if (m.name.find("wall") == std::string::npos && m.name != "floor" && m.name != "ceiling")
      continue;
    ++walls;
    EXPECT_EQ(m.TriangleCount(), 2u) << m.name;  // one quad
    for (size_t t = 0; t < m.TriangleCount(); ++t) {
      const point3 a = m.positions[m.indices[3 * t]] * inst.world;
      const point3 b = m.positions[m.indices[3 * t + 1]] * inst.world;
      const point3 c = m.positions[m.indices[3 * t + 2]] * inst.world;
      EXPECT_GT(((b - a) ^ (c - a)) * (centre - (a + b + c) / 3.0f), 0.0f) << m.name;
    }
  }
  EXPECT_EQ(walls, 5);

  const aabb3 box = s.Bounds();
  EXPECT_TRUE(ApproxEqual(box.min, {-2.775f, 0.0f, 0.0f}, 1e-4f)) << box.min;
  EXPECT_TRUE(ApproxEqual(box.max, {2.775f, 5.55f, 5.55f}, 1e-4f)) << box.max;

  int emissive = 0, rotatedBoxes = 0;
  for (const Instance& inst : s.instances) {
    const Material& mat = MaterialOf(s, inst);
    const aabb3 b = InstanceBounds(s, inst);
    if (mat.name == "red") {
      EXPECT_LT(b.Center().x, 0.0f);  // red on the left
    }
    if (mat.name == "green") {
      EXPECT_GT(b.Center().x, 0.0f);
    }
    if (mat.emissive.r + mat.emissive.g + mat.emissive.b > 0.0f) {
      ++emissive;
      EXPECT_GT(b.min.y, 5.0f);  // at the ceiling
    }
    if (s.meshes[inst.mesh].name == "box") {
      ++rotatedBoxes;
      EXPECT_GT(std::fabs(inst.world._13), 0.1f);  // turned about y
      EXPECT_GE(b.min.y, -1e-5f);
      EXPECT_TRUE(box.Contains(b.min) && box.Contains(b.max));
    }
  }
  EXPECT_EQ(emissive, 1);
  EXPECT_EQ(rotatedBoxes, 2);

  ASSERT_EQ(CountLights(s, LightType::Point), 1);
  const Light& bulb = s.lights[0];
  EXPECT_TRUE(box.Contains(bulb.position));
  EXPECT_GT(bulb.position.y, 5.0f);
  EXPECT_LT(bulb.position.y, 5.55f);

  ASSERT_EQ(s.cameras.size(), 1u);
  const Camera& cam = s.cameras[0];
  EXPECT_LT(cam.eye.z, 0.0f);  // in front of the open side, looking in
  EXPECT_GT(cam.target.z, cam.eye.z);
  EXPECT_NEAR(cam.fovX, DegToRad(40.0f), DegToRad(1.0f));
  // The back wall's corners are in view.
  for (const point3& p : {point3(-2.775f, 0.0f, 5.55f), point3(2.775f, 5.55f, 5.55f)}) {
    const point3 ndc = ToNdc(cam, p);
    EXPECT_LE(std::fabs(ndc.x), 1.0f) << p;
    EXPECT_LE(std::fabs(ndc.y), 1.0f) << p;
  }
}

TEST(Builtin, CubeIsTheSmallestScene) {
  const Scene s = MakeBuiltinScene("cube");
  ASSERT_EQ(s.instances.size(), 1u);
  EXPECT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].type, LightType::Directional);
  EXPECT_EQ(s.cameras.size(), 1u);
  EXPECT_EQ(s.TriangleCount(), 12u);
  const aabb3 b = s.Bounds();
  EXPECT_EQ(b.min, point3(-0.5f, -0.5f, -0.5f));
  EXPECT_EQ(b.max, point3(0.5f, 0.5f, 0.5f));
  const point3 ndc = ToNdc(s.cameras[0], point3());
  EXPECT_NEAR(ndc.x, 0.0f, 1e-5f);
  EXPECT_NEAR(ndc.y, 0.0f, 1e-5f);
}

TEST(Builtin, UnknownNameThrowsLoadErrorListingTheKnownNames) {
  try {
    MakeBuiltinScene("teapot-party");
    FAIL() << "no exception";
  } catch (const LoadError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("builtin:teapot-party"), std::string::npos) << what;
    for (const std::string& name : BuiltinSceneNames())
      EXPECT_NE(what.find(name), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace gimbal
