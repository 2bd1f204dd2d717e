#include "gimbal/io/scene_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "gimbal/core/error.hpp"
#include "gimbal/io/load_scene.hpp"

namespace gimbal {
namespace {

namespace fs = std::filesystem;

class SceneFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gimbal_scene_file_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  // The LoadError message for a scene file with `text`; fails the test when none is thrown.
  std::string ErrorFor(const std::string& text) {
    const std::string path = Write("bad.json", text);
    try {
      LoadSceneFile(path);
    } catch (const LoadError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();  // starts with the file
      return e.what();
    }
    ADD_FAILURE() << "no LoadError for " << text;
    return {};
  }
  fs::path dir_;
};

TEST_F(SceneFile, ReadsMaterialsLightsCamerasInDegrees) {
  const std::string path = Write("s.json", R"({
    "ambient": [0.1, 0.2, 0.3],
    "materials": [{"name": "red", "diffuse": [1, 0, 0], "specular": [0.5, 0.5, 0.5, 1], "power": 32,
                   "mirror": true, "reflectivity": 0.25}],
    "lights": [
      {"type": "directional", "direction": [0, -2, 0]},
      {"type": "point", "position": [1, 2, 3], "range": 50, "attenuation": [1, 0.1, 0.01],
       "diffuse": [1, 0.5, 0.25]},
      {"type": "spot", "position": [0, 5, 0], "direction": [0, -1, 0], "theta": 30, "phi": 60,
       "falloff": 2}
    ],
    "cameras": [{"name": "main", "eye": [0, 1, -5], "target": [0, 0, 0], "fov": 90, "near": 0.5,
                 "far": 200}]
  })");
  const Scene s = LoadSceneFile(path);
  EXPECT_TRUE(ApproxEqual(s.ambient, color4(0.1f, 0.2f, 0.3f, 1.0f)));
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].name, "red");
  EXPECT_EQ(s.materials[0].diffuse, color4(1, 0, 0, 1));
  EXPECT_EQ(s.materials[0].ambient, color4(1, 0, 0, 1));  // ambient follows diffuse by default
  EXPECT_EQ(s.materials[0].power, 32.0f);
  EXPECT_TRUE(s.materials[0].mirror);
  ASSERT_EQ(s.lights.size(), 3u);
  EXPECT_EQ(s.lights[0].type, LightType::Directional);
  EXPECT_TRUE(ApproxEqual(s.lights[0].direction, point3(0, -1, 0)));  // normalized
  EXPECT_EQ(s.lights[1].type, LightType::Point);
  EXPECT_EQ(s.lights[1].position, point3(1, 2, 3));
  EXPECT_EQ(s.lights[1].attenuation2, 0.01f);
  EXPECT_EQ(s.lights[1].specular, color4(1, 0.5f, 0.25f, 1));  // specular follows diffuse
  EXPECT_NEAR(s.lights[2].theta, DegToRad(30.0f), 1e-6f);
  EXPECT_NEAR(s.lights[2].phi, DegToRad(60.0f), 1e-6f);
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_EQ(s.cameras[0].name, "main");
  EXPECT_NEAR(s.cameras[0].fovX, kHalfPi, 1e-6f);
  EXPECT_EQ(s.cameras[0].zNear, 0.5f);
}

TEST_F(SceneFile, NestedFilesArePlacedByTheirTransformAndPathsAreRelative) {
  fs::create_directories(dir_ / "parts");
  Write("parts/lamp.json", R"({"lights": [{"type": "point", "position": [1, 0, 0]}],
                              "cameras": [{"eye": [0, 0, -1], "target": [0, 0, 0]}]})");
  // Scale 2, then 90 degrees of yaw (about y), then up 10: (1, 0, 0) -> (2, 0, 0) -> (0, 0, -2)
  // -> (0, 10, -2); the camera at (0, 0, -1) goes to (-2, 10, 0).
  const std::string path = Write("room.json", R"({"objects": [
      {"scene": "parts/lamp.json", "scale": 2, "rotate": [90, 0, 0], "translate": [0, 10, 0]}]})");
  SceneLoadReport report;
  const Scene s = LoadScene(path, {}, &report);
  EXPECT_EQ(report.format, "scene-file");
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_TRUE(ApproxEqual(s.lights[0].position, point3(0, 10, -2), 1e-5f)) << s.lights[0].position;
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_TRUE(ApproxEqual(s.cameras[0].eye, point3(-2, 10, 0), 1e-5f)) << s.cameras[0].eye;
  EXPECT_TRUE(ApproxEqual(s.cameras[0].up, point3(0, 1, 0), 1e-6f));
}

TEST_F(SceneFile, BuiltinObjectsTakeTheOverrideMaterial) {
  const std::string path = Write("two.json", R"({
    "materials": [{"name": "gold", "diffuse": [1, 0.8, 0.2], "specular": [1, 1, 1], "power": 50}],
    "objects": [{"scene": "builtin:cube", "material": "gold", "translate": [3, 0, 0]},
                {"scene": "builtin:cube", "scale": [1, 2, 1]}]})");
  const Scene s = LoadSceneFile(path);
  const Scene cube = LoadScene("builtin:cube");
  EXPECT_EQ(s.instances.size(), 2 * cube.instances.size());
  EXPECT_EQ(s.TriangleCount(), 2 * cube.TriangleCount());
  // The first object's ranges all use "gold" (material 0); the second keeps its own.
  for (const MeshRange& r : s.meshes[0].ranges) EXPECT_EQ(r.material, 0);
  EXPECT_EQ(s.materials.size(), 1 + cube.materials.size());
  const aabb3 b = s.Bounds();
  EXPECT_TRUE(ApproxEqual(b.max, point3(3.5f, 1.0f, 0.5f), 1e-5f)) << b.max;
  EXPECT_TRUE(ApproxEqual(b.min, point3(-0.5f, -1.0f, -0.5f), 1e-5f)) << b.min;
}

TEST_F(SceneFile, SelfInclusionStopsWithAnError) {
  const std::string path = Write("loop.json", R"({"objects": [{"scene": "loop.json"}]})");
  try {
    LoadSceneFile(path);
    FAIL();
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("nest more than 8"), std::string::npos) << e.what();
  }
}

TEST_F(SceneFile, BadInputIsOneLineNamingFieldAndProblem) {
  EXPECT_NE(ErrorFor("{\"lights\": [}").find("invalid JSON"), std::string::npos);
  EXPECT_NE(ErrorFor("{\"lights\": [}").find("(at offset 12)"), std::string::npos);
  EXPECT_NE(ErrorFor("[1, 2]").find("/: expected an object"), std::string::npos);
  // Found by the fuzzer: a number too large for a double is nlohmann's out_of_range.
  EXPECT_NE(ErrorFor(R"({"ambient": [0.4e4444444444, 0, 0]})").find("invalid JSON"),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"light": []})").find("/light: unknown field"), std::string::npos);
  EXPECT_NE(ErrorFor(R"({"lights": [{"type": "point", "position": [1, 2]}]})")
                .find("/lights/0/position: expected an array of 3 numbers"),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"lights": [{"type": "laser"}]})").find("/lights/0/type: expected"),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"lights": [{"type": "spot", "position": [0,0,0], "direction": [0,0,1],
                                       "theta": 90, "phi": 30}]})")
                .find("theta <= phi"),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"lights": [{"type": "directional", "direction": [0, 0, 0]}]})")
                .find("must not be zero"),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"ambient": [1e40, 0, 0]})").find("/ambient/0: number out of range"),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"ambient": "grey"})").find("/ambient: expected an array"),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"materials": [{"diffuse": [1, 1, 1]}]})").find("needs a \"name\""),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"materials": [{"name": "a"}, {"name": "a"}]})").find("duplicate"),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"objects": [{"scene": "nothere.json"}]})")
                .find("/objects/0/scene: " + (dir_ / "nothere.json").string() + ": cannot open"),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"objects": [{"scene": "x.json", "material": "gold"}]})")
                .find("no material named \"gold\""),
            std::string::npos);
  EXPECT_NE(ErrorFor(R"({"objects": [{"translate": [0, 0, 0]}]})").find("needs a \"scene\""),
            std::string::npos);
  EXPECT_NE(
      ErrorFor(R"({"cameras": [{"eye": [0, 0, 0], "target": [0, 0, 0]}]})").find("same point"),
      std::string::npos);
  EXPECT_NE(ErrorFor(R"({"cameras": [{"fov": 180}]})").find("/cameras/0/fov"), std::string::npos);
  EXPECT_NE(ErrorFor(R"({"materials": [{"name": "t", "texture": "missing.png"}]})")
                .find("/materials/0/texture"),
            std::string::npos);
}

TEST(SceneFileMissing, MissingFileIsALoadError) {
  EXPECT_THROW(LoadSceneFile("/nonexistent/scene.json"), LoadError);
}

}  // namespace
}  // namespace gimbal
