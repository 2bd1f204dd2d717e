// gimbal's rasterizer against Mesa's fixed-function OpenGL (OSMesa, llvmpipe) on real data:
// the same mesh, camera, lights and materials, Gouraud shading, PSNR over the whole image.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "gimbal/io/image.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/raster/renderer.hpp"
#include "osmesa/osmesa_peer.hpp"

namespace gimbal {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
const std::string kData = GIMBAL_DATA_DIR;
const std::string kBunny = kData + "/usr/share/glmark2/models/bunny.obj";
const std::string kMaps = kData + "/usr/share/games/openarena/baseoa/pak1-maps.pk3";

struct Pair {
  Image gimbal, mesa;
};

// Draws `scene` both ways. GIMBAL_COMPARE_DIR=folder saves both images there for a look.
Pair RenderBoth(const Scene& scene, const Camera& camera, const std::vector<Light>& lights,
                const color4& ambient, int width, int height, bool localViewer,
                const std::string& name) {
  RenderOptions o;
  o.width = width;
  o.height = height;
  o.shading = Shading::Gouraud;
  o.threads = 2;
  o.lighting.localViewer = localViewer;
  const View view = MakeView(camera, width, height);
  Pair p;
  Renderer(o).Render(scene, view, lights, ambient, p.gimbal);

  peers::OsmesaRenderer mesa(width, height);
  mesa.Upload(scene);
  mesa.SetLights(lights, ambient);
  peers::MesaView mv;
  mv.view = view.view;
  mv.projection = view.projection;
  mv.localViewer = localViewer;
  mesa.Draw(mv);
  p.mesa = mesa.Read();
  if (const char* dir = std::getenv("GIMBAL_COMPARE_DIR")) {
    WritePng(std::string(dir) + "/" + name + "-gimbal.png", p.gimbal);
    WritePng(std::string(dir) + "/" + name + "-mesa.png", p.mesa);
  }
  return p;
}

std::vector<Light> BunnyLights(const Scene& scene) {
  const aabb3 b = scene.Bounds();
  Light sun;
  sun.direction = point3(0.4f, -0.6f, 0.7f);
  sun.diffuse = color4(0.8f, 0.75f, 0.7f, 1);
  sun.specular = color4(0.6f, 0.6f, 0.6f, 1);
  Light lamp;
  lamp.type = LightType::Point;
  lamp.position = b.max + (b.max - b.min) * 0.3f;
  lamp.position.z = b.min.z - (b.max.z - b.min.z);
  lamp.diffuse = color4(0.3f, 0.4f, 0.8f, 1);
  lamp.specular = color4(0.5f, 0.5f, 0.9f, 1);
  lamp.ambient = color4(0.05f, 0.05f, 0.1f, 1);
  lamp.attenuation0 = 0.6f;
  lamp.attenuation1 = 0.5f / (b.max - b.min).Mag();
  return {sun, lamp};
}

TEST(MesaCompare, BunnyGouraudWithDirectionalAndPointLights) {
  if (!std::filesystem::exists(kBunny)) GTEST_SKIP() << "run scripts/fetch-data";
  Scene scene = LoadScene(kBunny);
  for (Material& m : scene.materials) {
    m.diffuse = color4(0.75f, 0.7f, 0.6f, 1);
    m.ambient = color4(0.75f, 0.7f, 0.6f, 1);
    m.specular = color4(0.4f, 0.4f, 0.4f, 1);
    m.emissive = color4(0.02f, 0.0f, 0.0f, 1);
    m.power = 24.0f;
  }
  const int w = 640, h = 480;
  const Camera camera = FramingCamera(scene, 50.0f * kPi / 180.0f, w, h);
  for (bool local : {true, false}) {
    const Pair p = RenderBoth(scene, camera, BunnyLights(scene), color4(0.1f, 0.1f, 0.12f, 1), w, h,
                              local, local ? "bunny" : "bunny-distant");
    const double psnr = peers::Psnr(p.gimbal, p.mesa);
    std::printf("bunny, local viewer %d: PSNR %.2f dB\n", int(local), psnr);
    EXPECT_GE(psnr, 40.0);
  }
}

TEST(MesaCompare, QuakeLevelViewGouraudLitAndTexturedWithLightmaps) {
  if (!std::filesystem::exists(kMaps)) GTEST_SKIP() << "run scripts/fetch-data";
  Scene level = LoadScene(kMaps + ":maps/oa_dm1.bsp");
  ASSERT_FALSE(level.cameras.empty());
  // The peer draws every surface opaque and one-sided: so does gimbal here (the shaders' blends,
  // invisible surfaces and skies have tests of their own, blend_test.cpp).
  for (Material& m : level.materials) {
    m.blend = BlendMode::Opaque;
    m.nodraw = m.sky = m.twoSided = false;
    m.skyFaces.fill(-1);
  }
  const int w = 640, h = 400;
  const Camera camera = level.cameras.front();

  // Lit: textures and lightmaps off on both sides, a directional light and ambient. The peer
  // does not use vertex colours (gimbal takes them as the diffuse colour, D3DMCS_COLOR1): drop
  // them.
  Scene lit = level;
  for (Mesh& m : lit.meshes) m.colors.clear();
  for (Material& m : lit.materials) {
    m.diffuseTexture = m.lightmap = -1;
    m.diffuse = m.ambient = color4(0.7f, 0.65f, 0.6f, 1);
    m.specular = color4(0.2f, 0.2f, 0.2f, 1);
    m.power = 16.0f;
  }
  Light sun;
  sun.direction = point3(0.3f, -1.0f, 0.45f);
  sun.specular = color4(0.5f, 0.5f, 0.5f, 1);
  const Pair a =
      RenderBoth(lit, camera, {sun}, color4(0.25f, 0.25f, 0.3f, 1), w, h, true, "oa_dm1-lit");
  const double psnrLit = peers::Psnr(a.gimbal, a.mesa);
  std::printf("oa_dm1 lit: PSNR %.2f dB\n", psnrLit);
  EXPECT_GE(psnrLit, 40.0);

  // Textured with lightmaps as in the game: the mip level choice is each implementation's own,
  // so the bound is lower.
  const Pair b = RenderBoth(level, camera, {}, color4(0, 0, 0, 1), w, h, true, "oa_dm1-textured");
  const double psnrTextured = peers::Psnr(b.gimbal, b.mesa);
  std::printf("oa_dm1 textured: PSNR %.2f dB\n", psnrTextured);
  EXPECT_GE(psnrTextured, 30.0);
}

}  // namespace
}  // namespace gimbal
