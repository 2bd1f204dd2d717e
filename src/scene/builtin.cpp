// Built-in scenes assembled from the primitive generators (see builtin.hpp).
#include "gimbal/scene/builtin.hpp"

#include <functional>
#include <utility>

#include "gimbal/core/error.hpp"
#include "gimbal/math/scalar.hpp"
#include "gimbal/scene/primitives.hpp"

namespace gimbal {
namespace {

// Ambient follows diffuse, as is usual for Direct3D 9 materials.
int AddMaterial(Scene& s, const char* name, const color4& diffuse,
                const color4& specular = color4::Black, float power = 0.0f,
                const color4& emissive = color4::Black) {
  Material m;
  m.name = name;
  m.diffuse = diffuse;
  m.ambient = diffuse;
  m.specular = specular;
  m.power = power;
  m.emissive = emissive;
  s.materials.push_back(m);
  return static_cast<int>(s.materials.size()) - 1;
}

void AddObject(Scene& s, Mesh mesh, const matrix4& world) {
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back({static_cast<int>(s.meshes.size()) - 1, world});
}

Scene Showcase() {
  Scene s;
  s.ambient = {0.15f, 0.15f, 0.18f, 1.0f};

  const int floor = AddMaterial(s, "floor", {0.6f, 0.6f, 0.6f, 1.0f});
  const int red =
      AddMaterial(s, "glossy red", {0.8f, 0.15f, 0.1f, 1.0f}, {0.9f, 0.9f, 0.9f, 1.0f}, 40.0f);
  const int blue = AddMaterial(s, "matte blue", {0.15f, 0.3f, 0.8f, 1.0f});
  const int gold =
      AddMaterial(s, "gold", {0.85f, 0.65f, 0.2f, 1.0f}, {1.0f, 0.9f, 0.6f, 1.0f}, 80.0f);
  const int green =
      AddMaterial(s, "satin green", {0.2f, 0.7f, 0.3f, 1.0f}, {0.3f, 0.3f, 0.3f, 1.0f}, 10.0f);
  const int violet = AddMaterial(s, "matte violet", {0.7f, 0.3f, 0.7f, 1.0f});
  const int porcelain =
      AddMaterial(s, "porcelain", {0.9f, 0.88f, 0.82f, 1.0f}, {0.8f, 0.8f, 0.8f, 1.0f}, 60.0f);

  // A finely divided floor so per-vertex lighting shows the point and spot pools.
  AddObject(s, Plane(12.0f, 12.0f, 24, 24, floor), matrix4());
  // Objects stand on the floor (y = 0); further objects go in this list.
  AddObject(s, Sphere(0.8f, 48, 24, red), matrix4::Translation({-2.4f, 0.8f, 0.6f}));
  AddObject(s, Box({0.6f, 0.6f, 0.6f}, blue),
            matrix4::YRot(DegToRad(30.0f)) * matrix4::Translation({-0.7f, 0.6f, 1.6f}));
  AddObject(s, Torus(0.6f, 0.2f, 48, 24, gold),
            matrix4::XRot(DegToRad(-60.0f)) * matrix4::Translation({0.8f, 0.9f, 0.2f}));
  AddObject(s, Cylinder(0.5f, 1.2f, 40, green), matrix4::Translation({2.5f, 0.6f, 1.2f}));
  AddObject(s, Cone(0.5f, 1.2f, 40, violet), matrix4::Translation({1.7f, 0.6f, -1.4f}));
  // Front left, under the point lamp, spout toward +x: x in [-2.54, -0.09], z in [-2.11, -0.59].
  AddObject(s, Teapot(1.2f, 8, porcelain), matrix4::Translation({-1.4f, 0.0f, -1.35f}));

  Light sun;
  sun.type = LightType::Directional;
  sun.direction = point3(0.5f, -1.0f, 0.8f).Normalized();
  sun.diffuse = {0.55f, 0.55f, 0.5f, 1.0f};
  sun.specular = {0.5f, 0.5f, 0.5f, 1.0f};
  s.lights.push_back(sun);

  Light lamp;
  lamp.type = LightType::Point;
  lamp.position = {-2.5f, 2.5f, -1.5f};
  lamp.diffuse = {0.9f, 0.6f, 0.3f, 1.0f};
  lamp.specular = {0.9f, 0.7f, 0.5f, 1.0f};
  lamp.range = 15.0f;
  lamp.attenuation0 = 1.0f;
  lamp.attenuation1 = 0.15f;
  lamp.attenuation2 = 0.05f;
  s.lights.push_back(lamp);

  Light spot;
  spot.type = LightType::Spot;
  spot.position = {2.5f, 4.5f, -1.0f};
  spot.direction = (point3(1.8f, 0.0f, 0.6f) - spot.position).Normalized();
  spot.diffuse = {0.4f, 0.6f, 1.0f, 1.0f};
  spot.specular = {0.4f, 0.6f, 1.0f, 1.0f};
  spot.range = 20.0f;
  spot.theta = DegToRad(25.0f);
  spot.phi = DegToRad(45.0f);
  spot.falloff = 1.0f;
  s.lights.push_back(spot);

  Camera cam;
  cam.name = "showcase";
  cam.eye = {0.0f, 3.0f, -7.0f};
  cam.target = {0.0f, 0.6f, 0.5f};
  cam.fovX = DegToRad(60.0f);
  cam.zNear = 0.1f;
  cam.zFar = 100.0f;
  s.cameras.push_back(cam);
  return s;
}

// The classic data is right-handed (+x to the camera's left); here x is mirrored so the red
// wall stays on the left, and 555 units become 5.55.
Scene Cornell() {
  constexpr float kSize = 5.55f, kHalf = 0.5f * kSize;
  Scene s;
  s.ambient = {0.1f, 0.1f, 0.1f, 1.0f};

  const int white = AddMaterial(s, "white", {0.73f, 0.73f, 0.73f, 1.0f});
  const int red = AddMaterial(s, "red", {0.63f, 0.065f, 0.05f, 1.0f});
  const int green = AddMaterial(s, "green", {0.14f, 0.45f, 0.091f, 1.0f});
  const int light = AddMaterial(s, "light", {0.78f, 0.78f, 0.78f, 1.0f}, color4::Black, 0.0f,
                                {1.0f, 0.87f, 0.67f, 1.0f});

  // Walls: the +y plane turned to face into the box; x in [-2.775, 2.775], y and z in [0, 5.55].
  auto wall = [&](const char* name, int material, const matrix4& world) {
    Mesh m = Plane(kSize, kSize, 1, 1, material);
    m.name = name;
    AddObject(s, std::move(m), world);
  };
  wall("floor", white, matrix4::Translation({0.0f, 0.0f, kHalf}));
  wall("ceiling", white, matrix4::XRot(kPi) * matrix4::Translation({0.0f, kSize, kHalf}));
  wall("back wall", white, matrix4::XRot(-kHalfPi) * matrix4::Translation({0.0f, kHalf, kSize}));
  wall("left wall", red, matrix4::ZRot(-kHalfPi) * matrix4::Translation({-kHalf, kHalf, kHalf}));
  wall("right wall", green, matrix4::ZRot(kHalfPi) * matrix4::Translation({kHalf, kHalf, kHalf}));

  // 165 x 165 x 165 and 165 x 330 x 165, turned about 17 degrees in opposite senses.
  AddObject(s, Box({0.825f, 0.825f, 0.825f}, white),
            matrix4::YRot(DegToRad(17.0f)) * matrix4::Translation({0.92f, 0.825f, 1.69f}));
  AddObject(s, Box({0.825f, 1.65f, 0.825f}, white),
            matrix4::YRot(DegToRad(-17.0f)) * matrix4::Translation({-0.91f, 1.65f, 3.51f}));

  // The 130 x 105 light, a hair below the ceiling so it never fights it for depth.
  Mesh lamp = Plane(1.30f, 1.05f, 1, 1, light);
  lamp.name = "ceiling light";
  AddObject(s, std::move(lamp),
            matrix4::XRot(kPi) * matrix4::Translation({0.0f, kSize - 0.01f, 2.795f}));

  Light bulb;
  bulb.type = LightType::Point;
  bulb.position = {0.0f, kSize - 0.25f, 2.795f};
  bulb.diffuse = {1.0f, 0.87f, 0.67f, 1.0f};
  bulb.specular = bulb.diffuse;
  bulb.range = 20.0f;
  bulb.attenuation0 = 1.0f;
  bulb.attenuation1 = 0.0f;
  bulb.attenuation2 = 0.04f;
  s.lights.push_back(bulb);

  // The classic camera: 8 units in front of the opening, 35 mm lens on a 25 mm film (39.3 deg).
  Camera cam;
  cam.name = "cornell";
  cam.eye = {0.0f, 2.73f, -8.0f};
  cam.target = {0.0f, 2.73f, 0.0f};
  cam.fovX = DegToRad(39.3f);
  cam.zNear = 0.1f;
  cam.zFar = 100.0f;
  s.cameras.push_back(cam);
  return s;
}

Scene Cube() {
  Scene s;
  const int grey = AddMaterial(s, "grey", {0.8f, 0.8f, 0.8f, 1.0f});
  AddObject(s, Box({0.5f, 0.5f, 0.5f}, grey), matrix4());

  Light sun;
  sun.type = LightType::Directional;
  sun.direction = point3(0.4f, -0.7f, 0.6f).Normalized();
  s.lights.push_back(sun);

  Camera cam;
  cam.name = "cube";
  cam.eye = {1.8f, 1.5f, -3.0f};
  cam.target = {0.0f, 0.0f, 0.0f};
  cam.fovX = DegToRad(60.0f);
  cam.zNear = 0.1f;
  cam.zFar = 100.0f;
  s.cameras.push_back(cam);
  return s;
}

struct Entry {
  const char* name;
  Scene (*make)();
};
constexpr Entry kScenes[] = {{"showcase", Showcase}, {"cornell", Cornell}, {"cube", Cube}};

}  // namespace

std::vector<std::string> BuiltinSceneNames() {
  std::vector<std::string> names;
  for (const Entry& e : kScenes) names.emplace_back(e.name);
  return names;
}

Scene MakeBuiltinScene(const std::string& name) {
  for (const Entry& e : kScenes)
    if (name == e.name) return e.make();
  std::string known;
  for (const Entry& e : kScenes) known += (known.empty() ? "" : ", ") + std::string(e.name);
  throw LoadError("builtin:" + name, "unknown built-in scene (known: " + known + ")");
}

}  // namespace gimbal
