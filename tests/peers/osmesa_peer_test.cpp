#include "osmesa/osmesa_peer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "gimbal/io/image.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/scene/primitives.hpp"

namespace gimbal::peers {
namespace {

constexpr double kPiD = 3.14159265358979323846;
// Odd sizes put the centre pixel's centre exactly on the view axis.
constexpr int kW = 65, kH = 49;
constexpr float kFovY = 1.5707964f;  // 90 degrees: view-space y = +-z at the top and bottom edges

struct Rgb {
  int r, g, b;
};
Rgb Channels(uint32_t p) { return {int(p & 0xFFu), int((p >> 8) & 0xFFu), int((p >> 16) & 0xFFu)}; }

struct Expected {
  double r, g, b;
};
int ToByte(double c) { return int(std::lround(std::clamp(c, 0.0, 1.0) * 255.0)); }

// The byte GL writes is within one step of the exact value (the brief's "1/255 + 1").
void ExpectPixel(const Image& image, int x, int y, Expected e, int tolerance = 1) {
  const Rgb got = Channels(image.At(x, y));
  EXPECT_NEAR(got.r, ToByte(e.r), tolerance) << "pixel " << x << "," << y;
  EXPECT_NEAR(got.g, ToByte(e.g), tolerance) << "pixel " << x << "," << y;
  EXPECT_NEAR(got.b, ToByte(e.b), tolerance) << "pixel " << x << "," << y;
}
void ExpectColor(const Image& image, int x, int y, const color4& c) {
  ExpectPixel(image, x, y, {c.r, c.g, c.b}, 0);
}

struct V3 {
  double x, y, z;
};
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double Dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 Unit(V3 a) {
  const double m = std::sqrt(Dot(a, a));
  return {a.x / m, a.y / m, a.z / m};
}

// A square facing -z (toward a camera looking down +z) of `cells` x `cells` quads, each split
// in two clockwise triangles (top-left, top-right, bottom-right) and (top-left, bottom-right,
// bottom-left), so the first vertex of both is the cell's top-left corner. uv (0, 0) is the top
// left corner, (1, 1) the bottom right. `reversed` winds every triangle the other way.
Mesh GridQuad(const point3& center, float half, int cells, int material, bool reversed = false) {
  Mesh m;
  for (int j = 0; j <= cells; ++j)
    for (int i = 0; i <= cells; ++i) {
      const float u = float(i) / float(cells), v = float(j) / float(cells);
      m.positions.push_back(center + point3(-half + 2.0f * half * u, half - 2.0f * half * v, 0));
      m.normals.push_back(point3(0.0f, 0.0f, -1.0f));
      m.uv0.push_back({u, v});
      m.uv1.push_back({u, v});
    }
  const auto at = [&](int i, int j) { return uint32_t(j * (cells + 1) + i); };
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      const uint32_t tl = at(i, j), tr = at(i + 1, j), bl = at(i, j + 1), br = at(i + 1, j + 1);
      if (reversed) {
        m.indices.insert(m.indices.end(), {tl, br, tr, tl, bl, br});
      } else {
        m.indices.insert(m.indices.end(), {tl, tr, br, tl, br, bl});
      }
    }
  m.ranges.push_back({0, uint32_t(m.indices.size()), material});
  return m;
}

// Adds the mesh with an identity world matrix.
void AddInstance(Scene& scene, Mesh mesh) {
  scene.meshes.push_back(std::move(mesh));
  scene.instances.push_back({int(scene.meshes.size() - 1), matrix4::Identity});
}

Material Emissive(const color4& c) {
  Material m;
  m.emissive = c;
  return m;
}

MesaView ViewFrom(const point3& eye, const point3& target, float zn = 0.1f, float zf = 100.0f) {
  MesaView v;
  v.view = matrix4::CameraLookAt(eye, target);
  v.projection = matrix4::PerspectiveFovLH(kFovY, float(kW) / float(kH), zn, zf);
  v.background = color4(0.0f, 0.0f, 0.25f, 1.0f);
  return v;
}
const color4 kBackground(0.0f, 0.0f, 0.25f, 1.0f);

TEST(OsmesaPeer, CreatesAContextAndNamesTheRenderer) {
  OsmesaRenderer r(kW, kH);
  EXPECT_EQ(r.Width(), kW);
  EXPECT_EQ(r.Height(), kH);
  EXPECT_FALSE(r.RendererName().empty());
  EXPECT_THROW(OsmesaRenderer(0, 10), std::invalid_argument);
  EXPECT_THROW(r.SetLights(std::vector<Light>(9), color4::Black), std::invalid_argument);
}

// Directional diffuse + light ambient + global ambient + emissive on a quad facing the camera:
// every pixel has the same colour, the D3D sum.
TEST(OsmesaPeer, DirectionalLightMatchesD3DFormulaEverywhere) {
  Scene scene;
  Material m;
  m.diffuse = {0.6f, 0.5f, 0.4f, 1.0f};
  m.ambient = {0.3f, 0.2f, 0.1f, 1.0f};
  m.emissive = {0.05f, 0.1f, 0.0f, 1.0f};
  scene.materials.push_back(m);
  AddInstance(scene, GridQuad({0, 0, 5}, 20.0f, 1, 0));
  Light light;
  light.direction = point3(0.3f, -0.4f, 0.866f);
  light.diffuse = {0.9f, 0.8f, 0.7f, 1.0f};
  light.ambient = {0.1f, 0.1f, 0.05f, 1.0f};
  const color4 global(0.2f, 0.3f, 0.4f, 1.0f);

  OsmesaRenderer r(kW, kH);
  r.Upload(scene);
  r.SetLights({light}, global);
  r.Draw(ViewFrom({0, 0, 0}, {0, 0, 1}));
  const Image image = r.Read();

  const double nDotL = Dot({0, 0, -1}, Unit({-0.3, 0.4, -0.866}));
  const Expected e{m.emissive.r + m.ambient.r * (double(global.r) + light.ambient.r) +
                       m.diffuse.r * light.diffuse.r * nDotL,
                   m.emissive.g + m.ambient.g * (double(global.g) + light.ambient.g) +
                       m.diffuse.g * light.diffuse.g * nDotL,
                   m.emissive.b + m.ambient.b * (double(global.b) + light.ambient.b) +
                       m.diffuse.b * light.diffuse.b * nDotL};
  const uint32_t first = image.At(0, 0);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      ASSERT_EQ(image.At(x, y), first) << "pixel " << x << "," << y;
    }
  ExpectPixel(image, 0, 0, e);
}

// A point light with attenuation, checked where a vertex sits exactly under the centre pixel
// (Gouraud: vertex colours are what the formula gives).
TEST(OsmesaPeer, PointLightAttenuationAtTheCentreVertex) {
  Scene scene;
  Material m;
  m.diffuse = {0.9f, 0.7f, 0.5f, 1.0f};
  m.ambient = {0.4f, 0.4f, 0.4f, 1.0f};
  scene.materials.push_back(m);
  AddInstance(scene, GridQuad({0, 0, 5}, 20.0f, 2, 0));  // 3 x 3 vertices, one at (0, 0, 5)
  Light light;
  light.type = LightType::Point;
  light.position = {1, 2, 1};
  light.diffuse = {1.0f, 0.9f, 0.8f, 1.0f};
  light.ambient = {0.2f, 0.2f, 0.2f, 1.0f};
  light.attenuation0 = 0.5f;
  light.attenuation1 = 0.1f;
  light.attenuation2 = 0.02f;

  OsmesaRenderer r(kW, kH);
  r.Upload(scene);
  r.SetLights({light}, color4(0.1f, 0.1f, 0.1f, 1.0f));
  r.Draw(ViewFrom({0, 0, 0}, {0, 0, 1}));
  const Image image = r.Read();

  const V3 toLight = V3{1, 2, 1} - V3{0, 0, 5};
  const double d = std::sqrt(Dot(toLight, toLight));
  const double atten = 1.0 / (0.5 + 0.1 * d + 0.02 * d * d);
  const double nDotL = Dot({0, 0, -1}, Unit(toLight));
  auto channel = [&](double cd, double ca, double ld, double la) {
    return ca * (0.1 + atten * la) + cd * ld * nDotL * atten;
  };
  ExpectPixel(image, kW / 2, kH / 2,
              {channel(m.diffuse.r, m.ambient.r, light.diffuse.r, light.ambient.r),
               channel(m.diffuse.g, m.ambient.g, light.diffuse.g, light.ambient.g),
               channel(m.diffuse.b, m.ambient.b, light.diffuse.b, light.ambient.b)});
}

// Specular with the local viewer at the quad's centre vertex, seen from off its axis: the
// halfway vector uses the direction from the vertex to the eye.
TEST(OsmesaPeer, SpecularWithTheLocalViewer) {
  Scene scene;
  Material m;
  m.diffuse = {0.2f, 0.2f, 0.2f, 1.0f};
  m.ambient = {0.0f, 0.0f, 0.0f, 1.0f};
  m.specular = {0.8f, 0.7f, 0.6f, 1.0f};
  m.power = 20.0f;
  scene.materials.push_back(m);
  AddInstance(scene, GridQuad({0, 0, 5}, 20.0f, 2, 0));  // a vertex at (0, 0, 5)
  const V3 eye{-2, 1, 0}, p{0, 0, 5}, n{0, 0, -1};
  // Near the mirror direction of the eye about the normal, so the highlight is strong.
  const V3 toLight = Unit(V3{2.5, -0.7, -5});
  Light light;
  light.direction = point3(float(-toLight.x), float(-toLight.y), float(-toLight.z));
  light.diffuse = {1.0f, 1.0f, 1.0f, 1.0f};
  light.specular = {1.0f, 0.9f, 1.0f, 1.0f};

  OsmesaRenderer r(kW, kH);
  r.Upload(scene);
  r.SetLights({light}, color4::Black);
  r.Draw(ViewFrom({-2, 1, 0}, {0, 0, 5}));  // the centre pixel looks at (0, 0, 5)
  const Image image = r.Read();
  const double nDotL = Dot(n, toLight);
  const V3 h = Unit(Unit(eye - p) + toLight);
  const double spec = std::pow(Dot(n, h), double(m.power));
  ASSERT_GT(spec, 0.3);
  ExpectPixel(image, kW / 2, kH / 2,
              {m.diffuse.r * nDotL + m.specular.r * light.specular.r * spec,
               m.diffuse.g * nDotL + m.specular.g * light.specular.g * spec,
               m.diffuse.b * nDotL + m.specular.b * light.specular.b * spec});
}

// At a vertex off the view axis the local and non-local viewers differ; the non-local one uses
// the camera axis toward the viewer.
TEST(OsmesaPeer, NonLocalViewerUsesTheCameraAxisTowardTheViewer) {
  Scene scene;
  Material m;
  m.diffuse = {0.0f, 0.0f, 0.0f, 1.0f};
  m.ambient = {0.0f, 0.0f, 0.0f, 1.0f};
  m.specular = {1.0f, 1.0f, 1.0f, 1.0f};
  m.power = 10.0f;
  scene.materials.push_back(m);
  AddInstance(scene, GridQuad({0, 0, 5}, 20.0f, 2, 0));
  // Camera looking straight at the quad: view vector (0, 0, -1) for the non-local viewer. A
  // light slightly off the normal gives a highlight there; with the axis pointing away from the
  // viewer ((0, 0, +1), GL's eye vector without the mirror) it would be black.
  const V3 toLight = Unit(V3{0.3, 0.2, -1});
  Light light;
  light.direction = point3(float(-toLight.x), float(-toLight.y), float(-toLight.z));
  OsmesaRenderer r(kW, kH);
  r.Upload(scene);
  r.SetLights({light}, color4::Black);
  MesaView v = ViewFrom({0, 0, 0}, {0, 0, 1});
  v.localViewer = false;
  r.Draw(v);
  const Image image = r.Read();
  const double spec = std::pow(Dot({0, 0, -1}, Unit(V3{0, 0, -1} + toLight)), 10.0);
  // Every vertex gets the same highlight, so the whole quad is uniform.
  ExpectPixel(image, 3, 3, {spec, spec, spec});
  ExpectPixel(image, kW / 2, kH / 2, {spec, spec, spec});
}

// Flat shading takes the first vertex's colour (D3DSHADE_FLAT), not the last (GL's default).
TEST(OsmesaPeer, FlatShadingUsesTheFirstVertex) {
  Scene scene;
  Material m;
  m.diffuse = {1.0f, 1.0f, 1.0f, 1.0f};
  m.ambient = {0.0f, 0.0f, 0.0f, 1.0f};
  scene.materials.push_back(m);
  Mesh quad = GridQuad({0, 0, 5}, 20.0f, 1, 0);
  for (size_t i = 1; i < quad.normals.size(); ++i) quad.normals[i] = point3(1, 0, 0);
  ASSERT_EQ(quad.indices[0], 0u);  // both triangles start at vertex 0, lit with N . L = 1
  ASSERT_EQ(quad.indices[3], 0u);
  AddInstance(scene, std::move(quad));
  Light light;
  light.direction = point3(0, 0, 1);
  OsmesaRenderer r(kW, kH);
  r.Upload(scene);
  r.SetLights({light}, color4::Black);
  MesaView v = ViewFrom({0, 0, 0}, {0, 0, 1});
  v.flat = true;
  r.Draw(v);
  Image image = r.Read();
  for (int y = 0; y < kH; y += 8)
    for (int x = 0; x < kW; x += 8) ExpectColor(image, x, y, color4::White);
  v.flat = false;  // Gouraud: dark toward the other corners
  r.Draw(v);
  image = r.Read();
  EXPECT_LT(Channels(image.At(kW - 1, kH - 1)).r, 200);
}

// The depth convention: a near quad drawn first occludes a far one drawn later; geometry in
// front of the near plane is clipped as gimbal's [0, 1] depth range says (without the depth
// remap GL would keep view depths down to -1).
TEST(OsmesaPeer, DepthTestAndNearPlane) {
  Scene scene;
  scene.materials.push_back(Emissive(color4::Red));
  scene.materials.push_back(Emissive(color4::Green));
  scene.materials.push_back(Emissive(color4::Yellow));
  AddInstance(scene, GridQuad({0, 0, 3}, 1.0f, 1, 0));            // near, small, drawn first
  AddInstance(scene, GridQuad({0, 0, 6}, 20.0f, 1, 1));           // far, everywhere
  AddInstance(scene, GridQuad({-0.9f, 0.7f, 0.8f}, 0.3f, 1, 2));  // in front of the near plane
  OsmesaRenderer r(kW, kH);
  r.Upload(scene);
  r.SetLights({}, color4::Black);
  r.Draw(ViewFrom({0, 0, 0}, {0, 0, 1}, 1.0f, 100.0f));
  const Image image = r.Read();
  ExpectColor(image, kW / 2, kH / 2, color4::Red);
  ExpectColor(image, 2, 2, color4::Green);  // where the clipped yellow quad would be
  ExpectColor(image, kW - 3, kH - 3, color4::Green);
}

// Culling: a quad wound counter-clockwise on screen disappears with Cull::CCW (D3D's default),
// shows with Cull::None and Cull::CW; a normal quad disappears with Cull::CW.
TEST(OsmesaPeer, Culling) {
  Scene front, back;
  front.materials.push_back(Emissive(color4::Red));
  back.materials.push_back(Emissive(color4::Red));
  AddInstance(front, GridQuad({0, 0, 5}, 2.0f, 1, 0));
  AddInstance(back, GridQuad({0, 0, 5}, 2.0f, 1, 0, /*reversed=*/true));
  OsmesaRenderer r(kW, kH);
  r.SetLights({}, color4::Black);
  MesaView v = ViewFrom({0, 0, 0}, {0, 0, 1});
  auto centre = [&](const Scene& scene, MesaView::Cull cull) {
    r.Upload(scene);
    v.cull = cull;
    r.Draw(v);
    return r.Read().At(kW / 2, kH / 2);
  };
  const uint32_t red = Image::PackRgba8(color4::Red), bg = Image::PackRgba8(kBackground);
  EXPECT_EQ(centre(back, MesaView::Cull::CCW), bg);
  EXPECT_EQ(centre(back, MesaView::Cull::None), red);
  EXPECT_EQ(centre(back, MesaView::Cull::CW), red);
  EXPECT_EQ(centre(front, MesaView::Cull::CCW), red);
  EXPECT_EQ(centre(front, MesaView::Cull::None), red);
  EXPECT_EQ(centre(front, MesaView::Cull::CW), bg);
}

// A quad up and to the left in view space lands in the upper left of the Image (top row
// first), and only there.
TEST(OsmesaPeer, Orientation) {
  Scene scene;
  scene.materials.push_back(Emissive(color4::Red));
  // At z = 5 the view spans y in [-5, 5] and x in [-5 * 65/49, +5 * 65/49].
  AddInstance(scene, GridQuad({-3.3f, 2.5f, 5}, 1.0f, 1, 0));
  OsmesaRenderer r(kW, kH);
  r.Upload(scene);
  r.SetLights({}, color4::Black);
  r.Draw(ViewFrom({0, 0, 0}, {0, 0, 1}));
  const Image image = r.Read();
  ExpectColor(image, kW / 4, kH / 4, color4::Red);
  ExpectColor(image, 3 * kW / 4, kH / 4, kBackground);
  ExpectColor(image, kW / 4, 3 * kH / 4, kBackground);
  ExpectColor(image, 3 * kW / 4, 3 * kH / 4, kBackground);
}

// A 2x2 texture (red, green / blue, white from the top) shows each texel in its corner. Clamp
// wrapping keeps the corners' bilinear samples from blending in the opposite edge.
TEST(OsmesaPeer, TextureTexelsInTheRightCorners) {
  Scene scene;
  Texture t;
  t.levels.push_back({2,
                      2,
                      {Image::PackRgba8(color4::Red), Image::PackRgba8(color4::Green),
                       Image::PackRgba8(color4::Blue), Image::PackRgba8(color4::White)}});
  t.BuildMips();
  t.wrapU = t.wrapV = WrapMode::Clamp;
  scene.textures.push_back(t);
  Material m = Emissive(color4::White);  // lit colour white: the texel shows unchanged
  m.diffuseTexture = 0;
  scene.materials.push_back(m);
  AddInstance(scene, GridQuad({0, 0, 5}, 3.0f, 1, 0));  // 3 / 5 of the half height
  OsmesaRenderer r(kW, kH);
  r.Upload(scene);
  r.SetLights({}, color4::Black);
  r.Draw(ViewFrom({0, 0, 0}, {0, 0, 1}));
  const Image image = r.Read();
  // The quad spans about 29 pixels around the centre: sample 3 pixels in from its corners.
  const int cx = kW / 2, cy = kH / 2, in = 11;
  ExpectColor(image, cx - in, cy - in, color4::Red);
  ExpectColor(image, cx + in, cy - in, color4::Green);
  ExpectColor(image, cx - in, cy + in, color4::Blue);
  ExpectColor(image, cx + in, cy + in, color4::White);
  ExpectColor(image, 1, 1, kBackground);
}

// Quake III style: lighting off, diffuse texture times lightmap (uv1).
TEST(OsmesaPeer, LightmapModulatesTheDiffuseTexture) {
  Scene scene;
  Texture diffuse, lightmap;
  diffuse.levels.push_back({1, 1, {Image::PackRgba8(color4(0.8f, 0.6f, 1.0f, 1.0f))}});
  lightmap.levels.push_back({1, 1, {Image::PackRgba8(color4(0.5f, 1.0f, 0.25f, 1.0f))}});
  scene.textures = {diffuse, lightmap};
  Material m;
  m.diffuse = color4::Black;  // ignored: lighting is off for lightmapped materials
  m.diffuseTexture = 0;
  m.lightmap = 1;
  scene.materials.push_back(m);
  AddInstance(scene, GridQuad({0, 0, 5}, 20.0f, 1, 0));
  OsmesaRenderer r(kW, kH);
  r.Upload(scene);
  r.SetLights({}, color4::Black);
  r.Draw(ViewFrom({0, 0, 0}, {0, 0, 1}));
  const Rgb texel = Channels(Image::PackRgba8(color4(0.8f, 0.6f, 1.0f, 1.0f)));
  const Rgb light = Channels(Image::PackRgba8(color4(0.5f, 1.0f, 0.25f, 1.0f)));
  ExpectPixel(
      r.Read(), kW / 2, kH / 2,
      {texel.r * light.r / 65025.0, texel.g * light.g / 65025.0, texel.b * light.b / 65025.0});
}

// A tessellated sphere lit from the camera: its silhouette has the projected size gimbal's
// projection gives (radius tan(asin(r / d)) / tan(fovY / 2) * H / 2 pixels) and its centre the
// full diffuse colour.
TEST(OsmesaPeer, SphereSizeAndCentreColour) {
  constexpr int kSide = 201;
  Scene scene;
  Material m;
  m.diffuse = {0.7f, 0.6f, 0.5f, 1.0f};
  m.ambient = {0.5f, 0.5f, 0.5f, 1.0f};
  scene.materials.push_back(m);
  AddInstance(scene, Sphere(1.0f, 96, 48, 0));
  Light light;
  light.direction = point3(0, 0, 1);
  OsmesaRenderer r(kSide, kSide);
  r.Upload(scene);
  r.SetLights({light}, color4(0.2f, 0.2f, 0.2f, 1.0f));
  MesaView v;
  v.view = matrix4::CameraLookAt({0, 0, -4}, {0, 0, 0});
  v.projection = matrix4::PerspectiveFovLH(kFovY, 1.0f, 0.1f, 100.0f);
  r.Draw(v);
  const Image image = r.Read();
  ExpectPixel(image, kSide / 2, kSide / 2, {0.7 + 0.1, 0.6 + 0.1, 0.5 + 0.1}, 2);
  size_t covered = 0;
  for (uint32_t p : image.pixels) covered += (p & 0xFFFFFFu) != 0;
  const double radius = std::tan(std::asin(1.0 / 4.0)) * kSide / 2.0;
  EXPECT_NEAR(double(covered) / (kPiD * radius * radius), 1.0, 0.03);
}

// A mesh without normals gets the zero normal: ambient and emissive only, as gimbal's lighting
// does for a zero normal.
TEST(OsmesaPeer, MeshWithoutNormalsGetsNoDiffuseOrSpecular) {
  Scene scene;
  Material m;
  m.diffuse = {0.6f, 0.5f, 0.4f, 1.0f};
  m.ambient = {0.3f, 0.2f, 0.1f, 1.0f};
  m.specular = {1.0f, 1.0f, 1.0f, 1.0f};
  m.power = 4.0f;
  m.emissive = {0.05f, 0.1f, 0.0f, 1.0f};
  scene.materials.push_back(m);
  Mesh quad = GridQuad({0, 0, 5}, 20.0f, 1, 0);
  quad.normals.clear();
  AddInstance(scene, std::move(quad));
  Light light;
  light.direction = point3(0.3f, -0.4f, 0.866f);
  OsmesaRenderer r(kW, kH);
  r.Upload(scene);
  r.SetLights({light}, color4(0.2f, 0.3f, 0.4f, 1.0f));
  r.Draw(ViewFrom({0, 0, 0}, {0, 0, 1}));
  ExpectPixel(r.Read(), 5, 5, {0.05 + 0.3 * 0.2, 0.1 + 0.2 * 0.3, 0.1 * 0.4});
}

TEST(OsmesaPeer, Psnr) {
  Image a(10, 10, 0xFF102030u), b = a;
  EXPECT_EQ(Psnr(a, b), std::numeric_limits<double>::infinity());
  b.At(3, 4) = 0xFF10201Au;  // red 0x30 -> 0x1A: one channel of one pixel off by 22
  // MSE = 22^2 / (3 * 100); PSNR = 10 log10(255^2 / MSE).
  EXPECT_NEAR(Psnr(a, b), 10.0 * std::log10(255.0 * 255.0 * 300.0 / (22.0 * 22.0)), 1e-9);
  b.At(0, 0) = 0x00102030u;  // alpha is not counted
  EXPECT_NEAR(Psnr(a, b), 10.0 * std::log10(255.0 * 255.0 * 300.0 / (22.0 * 22.0)), 1e-9);
  EXPECT_THROW(Psnr(a, Image(10, 11)), std::invalid_argument);
}

// A timing check, not a test: run alone (LP_NUM_THREADS is process-wide) with
// (GIMBAL_PEER_PNG=file.png also writes the frame)
//   gimbal_tests --gtest_also_run_disabled_tests --gtest_filter='*DISABLED_BunnyTiming'
TEST(OsmesaPeer, DISABLED_BunnyTiming) {
  const std::string path = std::string(GIMBAL_DATA_DIR) + "/usr/share/glmark2/models/bunny.obj";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " missing (scripts/fetch-data)";
  const Scene scene = LoadScene(path);
  constexpr int kWidth = 1920, kHeight = 1080;
  std::optional<OsmesaRenderer> peer;
  try {
    peer.emplace(kWidth, kHeight, 2);
  } catch (const std::logic_error& e) {
    GTEST_SKIP() << e.what();  // another test fixed the thread count first
  }
  OsmesaRenderer& r = *peer;
  r.Upload(scene);
  Light light;
  light.direction = point3(0.3f, -0.5f, 1.0f);
  r.SetLights({light}, scene.ambient);
  const aabb3 bounds = scene.Bounds();
  const point3 centre = (bounds.min + bounds.max) * 0.5f;
  const float radius = (bounds.max - bounds.min).Mag() * 0.5f;
  MesaView v;
  const float fovY = 0.8f;
  v.view = matrix4::CameraLookAt(centre - point3(0, 0, 1.1f * radius / std::sin(fovY / 2)), centre);
  v.projection = matrix4::PerspectiveFovLH(fovY, float(kWidth) / float(kHeight), 0.01f * radius,
                                           10.0f * radius);
  r.Draw(v);  // warm-up
  std::vector<double> ms;
  for (int i = 0; i < 30; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    r.Draw(v);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  std::printf("%s: %zu triangles at %dx%d, median %.2f ms (min %.2f, max %.2f)\n",
              r.RendererName().c_str(), scene.TriangleCount(), kWidth, kHeight, ms[ms.size() / 2],
              ms.front(), ms.back());
  const Image image = r.Read();
  size_t covered = 0;
  for (uint32_t p : image.pixels) covered += (p & 0xFFFFFFu) != 0;
  std::printf("the bunny covers %.1f%% of the frame\n",
              100.0 * double(covered) / double(image.pixels.size()));
  EXPECT_GT(covered, image.pixels.size() / 20);  // the bunny is on screen
  if (const char* out = std::getenv("GIMBAL_PEER_PNG")) WritePng(out, image);
}

}  // namespace
}  // namespace gimbal::peers
