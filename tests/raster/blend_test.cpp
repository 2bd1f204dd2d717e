// Blended, invisible and two-sided materials in the rasterizer, on a tiny crafted scene whose
// colours are exact (unlit: texture * a white lightmap): a blended square's pixels are the
// blend formula of its colour and the opaque colour behind it, computed here in double; blended
// squares behind an opaque one change nothing; overlapping alpha squares are drawn far to near
// whatever their order in the mesh; a nodraw square draws nothing; every SIMD level agrees.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "gimbal/core/cpu.hpp"
#include "gimbal/raster/renderer.hpp"
#include "gimbal/scene/scene.hpp"
#include "gimbal/shade/cube_map.hpp"
#include "gimbal/shade/image.hpp"
#include "gimbal/shade/view.hpp"

namespace gimbal {
namespace {

constexpr int kW = 96, kH = 64;

Texture Solid(uint32_t rgba) {
  Texture t;
  t.levels.push_back({1, 1, {rgba}});
  return t;
}

uint32_t Rgba(int r, int g, int b, int a) {
  return uint32_t(r) | uint32_t(g) << 8 | uint32_t(b) << 16 | uint32_t(a) << 24;
}

struct Square {
  float half, z;
  uint32_t colour;
  BlendMode blend = BlendMode::Opaque;
  bool nodraw = false, twoSided = false, flipped = false;
};

// Squares centred on the view axis at depth z, each with its own material.
Scene MakeScene(const std::vector<Square>& squares) {
  Scene s;
  s.textures.push_back(Solid(0xFFFFFFFFu));  // the white lightmap
  Mesh m;
  for (const Square& q : squares) {
    const auto base = static_cast<uint32_t>(m.positions.size());
    const float h = q.half;
    for (const point3& p :
         {point3(-h, -h, q.z), point3(-h, h, q.z), point3(h, h, q.z), point3(h, -h, q.z)}) {
      m.positions.push_back(p);
      m.normals.push_back({0, 0, -1});
      m.uv0.push_back({0.5f, 0.5f});
      m.uv1.push_back({0.5f, 0.5f});
    }
    MeshRange r;
    r.firstIndex = static_cast<uint32_t>(m.indices.size());
    r.indexCount = 6;
    r.material = static_cast<int>(s.materials.size());
    if (q.flipped)
      m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
    else
      m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    m.ranges.push_back(r);
    Material mat;
    mat.diffuse = mat.ambient = color4::White;
    mat.diffuseTexture = static_cast<int>(s.textures.size());
    mat.lightmap = 0;
    mat.blend = q.blend;
    mat.nodraw = q.nodraw;
    mat.twoSided = q.twoSided;
    s.textures.push_back(Solid(q.colour));
    s.materials.push_back(mat);
  }
  s.meshes.push_back(std::move(m));
  s.instances.push_back({0, matrix4::Identity});
  return s;
}

Image Draw(const Scene& s, SimdLevel level = SimdLevel::Scalar,
           Shading shading = Shading::Gouraud) {
  RenderOptions o;
  o.width = kW;
  o.height = kH;
  o.threads = 2;
  o.simd = level;
  o.shading = shading;
  o.background = color4(0.1f, 0.2f, 0.3f, 1.0f);
  Camera c;
  c.eye = {0, 0, 0};
  c.target = {0, 0, 1};
  c.fovX = 1.5707964f;
  c.zNear = 0.5f;
  c.zFar = 100.0f;
  Renderer r(o);
  Image out;
  r.Render(s, MakeView(c, kW, kH), out);
  return out;
}

int Channel(uint32_t p, int k) { return int((p >> (8 * k)) & 0xFFu); }

// The formula in double, from bytes.
uint32_t Expected(BlendMode mode, uint32_t src, uint32_t dst) {
  uint32_t out = dst & 0xFF000000u;
  const double a = Channel(src, 3) / 255.0;
  for (int k = 0; k < 3; ++k) {
    const double s = Channel(src, k) / 255.0, d = Channel(dst, k) / 255.0;
    double v = s;
    if (mode == BlendMode::Add) v = s + d;
    if (mode == BlendMode::Multiply) v = s * d;
    if (mode == BlendMode::Alpha) v = s * a + d * (1 - a);
    out |= uint32_t(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)) << (8 * k);
  }
  return out;
}

// Every channel within one step (float against double rounding).
bool Near(uint32_t a, uint32_t b) {
  for (int k = 0; k < 4; ++k)
    if (std::abs(Channel(a, k) - Channel(b, k)) > 1) return false;
  return true;
}

const uint32_t kBack = Rgba(200, 100, 50, 255), kFront = Rgba(40, 180, 120, 96);

TEST(Blend, PixelsFollowTheFormula) {
  const Image opaque = Draw(MakeScene({{10, 5, kBack}}));
  const uint32_t centre = opaque.pixels[size_t(kH / 2) * kW + kW / 2];
  ASSERT_EQ(centre & 0xFFFFFFu, kBack & 0xFFFFFFu);
  for (const BlendMode mode : {BlendMode::Add, BlendMode::Multiply, BlendMode::Alpha}) {
    const Image front = Draw(MakeScene({{10, 5, kBack}, {1, 3, kFront, mode}}));
    size_t blended = 0;
    for (size_t i = 0; i < front.pixels.size(); ++i) {
      const uint32_t p = front.pixels[i], d = opaque.pixels[i];
      if (p == d) continue;
      ++blended;
      ASSERT_TRUE(Near(p, Expected(mode, kFront, d)))
          << int(mode) << " at " << i << ": " << std::hex << p << " vs "
          << Expected(mode, kFront, d);
    }
    // The square's half-width 1 at depth 3 covers a third of the half-screen: about
    // (96 / 3) x (96 / 3) pixels.
    EXPECT_GT(blended, 900u) << int(mode);
    EXPECT_LT(blended, 1100u) << int(mode);
  }
}

TEST(Blend, BehindAnOpaqueSurfaceNothingChanges) {
  const Image opaque = Draw(MakeScene({{10, 5, kBack}}));
  for (const BlendMode mode : {BlendMode::Add, BlendMode::Multiply, BlendMode::Alpha})
    EXPECT_EQ(Draw(MakeScene({{10, 5, kBack}, {1, 7, kFront, mode}})).pixels, opaque.pixels);
}

TEST(Blend, AlphaSquaresAreDrawnFarToNear) {
  const uint32_t nearColour = Rgba(255, 0, 0, 128), farColour = Rgba(0, 0, 255, 128);
  const Square back{10, 8, kBack}, nearSq{1, 3, nearColour, BlendMode::Alpha},
      farSq{1, 4, farColour, BlendMode::Alpha};
  const Image a = Draw(MakeScene({back, nearSq, farSq}));
  const Image b = Draw(MakeScene({back, farSq, nearSq}));
  EXPECT_EQ(a.pixels, b.pixels);
  const size_t centre = size_t(kH / 2) * kW + kW / 2;
  const uint32_t want =
      Expected(BlendMode::Alpha, nearColour, Expected(BlendMode::Alpha, farColour, kBack));
  EXPECT_TRUE(Near(a.pixels[centre], want)) << std::hex << a.pixels[centre] << " vs " << want;
}

TEST(Blend, NodrawDrawsNothingAndTwoSidedIsNotCulled) {
  const Image opaque = Draw(MakeScene({{10, 5, kBack}}));
  EXPECT_EQ(Draw(MakeScene({{10, 5, kBack}, {1, 3, kFront, BlendMode::Opaque, true}})).pixels,
            opaque.pixels);
  // A square seen from behind: culled unless two-sided.
  Square back{1, 3, kFront};
  back.flipped = true;
  EXPECT_EQ(Draw(MakeScene({{10, 5, kBack}, back})).pixels, opaque.pixels);
  back.twoSided = true;
  const Image two = Draw(MakeScene({{10, 5, kBack}, back}));
  EXPECT_EQ(two.pixels[size_t(kH / 2) * kW + kW / 2] & 0xFFFFFFu, kFront & 0xFFFFFFu);
}

TEST(Blend, EverySimdLevelAndModelAgrees) {
  const Scene s = MakeScene({{10, 5, kBack},
                             {1, 3, kFront, BlendMode::Add},
                             {2, 4, Rgba(10, 20, 30, 200), BlendMode::Alpha},
                             {0.5f, 2, Rgba(128, 128, 255, 255), BlendMode::Multiply}});
  for (const Shading shading : {Shading::Flat, Shading::Gouraud, Shading::Phong}) {
    const Image ref = Draw(s, SimdLevel::Scalar, shading);
    for (const SimdLevel level : {SimdLevel::SSE2, SimdLevel::AVX2}) {
      if (level > DetectSimdLevel()) continue;
      EXPECT_EQ(Draw(s, level, shading).pixels, ref.pixels) << int(level) << " " << int(shading);
    }
  }
}

}  // namespace
}  // namespace gimbal

namespace gimbal {
namespace {

// Quake III's ramp against its formula in double, for every byte, a few gammas and shifts.
TEST(GammaRamp, MatchesTheFormula) {
  Image img(256, 1);
  for (int i = 0; i < 256; ++i) img.pixels[size_t(i)] = Rgba(i, 255 - i, i / 2, 77);
  for (const float gamma : {1.0f, 1.3f, 0.8f}) {
    for (const int bits : {0, 1, 2}) {
      Image out = img;
      ApplyGammaRamp(out, gamma, bits);
      for (int i = 0; i < 256; ++i) {
        const uint32_t p = out.pixels[size_t(i)], in = img.pixels[size_t(i)];
        EXPECT_EQ(Channel(p, 3), 77);
        for (int k = 0; k < 3; ++k) {
          const double c = Channel(in, k) / 255.0;
          const long v = std::min(
              255L, std::lround(std::floor(255.0 * std::pow(c, 1.0 / gamma) + 0.5)) << bits);
          ASSERT_EQ(Channel(p, k), v) << i << " " << k << " " << gamma << " " << bits;
        }
      }
    }
  }
}

}  // namespace
}  // namespace gimbal

namespace gimbal {
namespace {

TEST(CubeMap, LookupInvertsDirection) {
  for (int face = 0; face < 6; ++face)
    for (const float u : {0.05f, 0.3f, 0.5f, 0.9f})
      for (const float v : {0.1f, 0.5f, 0.77f}) {
        const CubeTexel c = CubeLookup(CubeDirection(face, u, v) * 3.0f);
        EXPECT_EQ(c.face, face);
        EXPECT_NEAR(c.u, u, 1e-6f);
        EXPECT_NEAR(c.v, v, 1e-6f);
      }
  // The axes' own faces, and up on the +z face's top row.
  EXPECT_EQ(CubeLookup({0, 1, 0}).face, 2);
  EXPECT_EQ(CubeLookup({0, 0, -1}).face, 5);
  EXPECT_LT(CubeLookup({0, 0.5f, 1}).v, 0.5f);
}

// A sky square in front of the eye shows the cube's face along each view axis, whatever the
// square's own texture: six faces of six colours, looked at along +x, -x, +y, -y, +z, -z.
TEST(CubeMap, SkySurfacesShowTheCubeByDirection) {
  const uint32_t colours[6] = {Rgba(255, 0, 0, 255),   Rgba(0, 255, 0, 255),
                               Rgba(0, 0, 255, 255),   Rgba(255, 255, 0, 255),
                               Rgba(0, 255, 255, 255), Rgba(255, 0, 255, 255)};
  Scene s;
  s.textures.push_back(Solid(0xFFFFFFFFu));
  s.textures.push_back(Solid(Rgba(9, 9, 9, 255)));
  Material m;
  m.diffuseTexture = 1;
  m.lightmap = 0;
  m.sky = true;
  m.twoSided = true;
  for (int f = 0; f < 6; ++f) {
    m.skyFaces[size_t(f)] = static_cast<int>(s.textures.size());
    s.textures.push_back(Solid(colours[f]));
  }
  s.materials.push_back(m);
  // A cube of sky around the eye (two-sided: its windings do not matter).
  Mesh mesh;
  for (int f = 0; f < 6; ++f) {
    const auto base = static_cast<uint32_t>(mesh.positions.size());
    static constexpr float kCorners[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (const auto& [u, v] : kCorners) {
      mesh.positions.push_back(CubeDirection(f, u, v) * 10.0f);
      mesh.uv0.push_back({u, v});
      mesh.uv1.push_back({u, v});
      mesh.normals.push_back({0, 1, 0});
    }
    mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
  mesh.ranges.push_back({0, static_cast<uint32_t>(mesh.indices.size()), 0});
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back({0, matrix4::Identity});
  const point3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (const SimdLevel level : {SimdLevel::Scalar, SimdLevel::SSE2, SimdLevel::AVX2}) {
    if (level > DetectSimdLevel()) continue;
    for (int f = 0; f < 6; ++f) {
      RenderOptions o;
      o.width = kW;
      o.height = kH;
      o.threads = 2;
      o.simd = level;
      Camera c;
      c.eye = {0, 0, 0};
      c.target = axes[f];
      c.up = f == 2 || f == 3 ? point3(0, 0, 1) : point3(0, 1, 0);
      c.zNear = 0.5f;
      c.zFar = 100.0f;
      Renderer r(o);
      Image out;
      r.Render(s, MakeView(c, kW, kH), out);
      EXPECT_EQ(out.pixels[size_t(kH / 2) * kW + kW / 2], colours[f]) << f << " " << int(level);
      // No pixel shows the square's own texture.
      EXPECT_EQ(std::count(out.pixels.begin(), out.pixels.end(), Rgba(9, 9, 9, 255)), 0);
    }
  }
}

}  // namespace
}  // namespace gimbal
