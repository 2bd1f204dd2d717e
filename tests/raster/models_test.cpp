// The shading models' four-lane forms (Shade4) against their scalar references (Shade), lane by
// lane, on every covered pixel of a few triangles: the bytes the SSE2 tile stage must match.
// The eight-lane forms (model_*_avx2.hpp) are compared through the renderer (RendererSimd in
// renderer_test.cpp), as the AVX2 kernels are not callable on their own.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "gimbal/math/matrix4.hpp"
#include "raster/models.hpp"
#include "raster/setup.hpp"

namespace gimbal::detail {
namespace {

constexpr int kSize = 64;

struct Setting {
  LightRig rig;
  ShadeEnv env;
  Texture texture;
  FrameMaterial plain, textured;
  Setting() {
    Light sun;
    sun.direction = point3(0.3f, -0.5f, 1.0f).Normalized();
    Light spot;
    spot.type = LightType::Point;
    spot.position = point3(0.5f, 0.5f, 1.0f);
    spot.specular = color4(0.9f, 0.7f, 0.5f, 1.0f);
    const std::array<Light, 2> lights = {sun, spot};
    rig.Set(lights, color4(0.1f, 0.1f, 0.1f, 1.0f), matrix4::Identity);
    env.rig = &rig;
    texture.levels.push_back({8, 8, std::vector<uint32_t>(64)});
    for (uint32_t i = 0; i < 64; ++i) texture.levels[0].texels[i] = 0x80000000u | (i * 0x030507u);
    texture.BuildMips();
    plain.colors = {color4(0.2f, 0.3f, 0.4f, 1.0f), color4(0.8f, 0.6f, 0.4f, 0.75f),
                    color4(0.5f, 0.5f, 0.5f, 1.0f), color4(0.05f, 0.0f, 0.0f, 0.0f), 12.0f};
    textured = plain;
    textured.texture = &texture;
    plain.plain = true;
  }
};

// Three vertices in view space with normals, uvs and vertex colours.
std::array<Varying, 3> Vertices() {
  std::array<Varying, 3> v;
  const point3 p[3] = {{0.1f, 0.2f, 2.0f}, {0.9f, 0.3f, 3.0f}, {0.4f, 0.9f, 2.5f}};
  for (int k = 0; k < 3; ++k) {
    v[size_t(k)].position = p[k];
    v[size_t(k)].normal = point3(0.2f * float(k), 0.3f, -1.0f).Normalized();
    v[size_t(k)].uv0 = {0.3f * float(k), 1.0f - 0.4f * float(k)};
    v[size_t(k)].diffuse = color4(1.0f - 0.3f * float(k), 0.5f, 0.2f * float(k), 1.0f);
  }
  return v;
}

// The triangles (X, Y in fixed point, clockwise on the y-down screen) over a 64 x 64 frame.
struct Screen {
  int32_t X[3], Y[3];
};
const Screen kScreens[] = {
    {{3 * kSubPixel + 17, 60 * kSubPixel, 10 * kSubPixel + 5},
     {2 * kSubPixel, 20 * kSubPixel + 99, 61 * kSubPixel}},
    {{30 * kSubPixel, 37 * kSubPixel + 128, 31 * kSubPixel},
     {5 * kSubPixel, 9 * kSubPixel, 12 * kSubPixel}},
};

// Compares Model::Shade4 with Model::Shade at every covered pixel of each triangle, on `m`.
template <class Model>
void ExpectFourLanesGiveTheReferenceBytes(const Setting& s, const FrameMaterial& m) {
  std::array<Varying, 3> v = Vertices();
  if constexpr (Model::kLitVertices)
    for (Varying& x : v) Model::LightVertex(s.rig, m, true, true, x);
  for (const Screen& screen : kScreens) {
    const float z[3] = {0.2f, 0.5f, 0.8f};
    TriSetup t;
    ASSERT_TRUE(SetupGeometry(screen.X, screen.Y, z, kSize, kSize, t));
    for (int k = 0; k < 3; ++k) t.invW[k] = 1.0f / v[size_t(k)].position.z;
    t.v0 = &v[0];
    t.dv[0] = 1;
    t.dv[1] = 2;
    t.material = 0;
    t.opaque = t.noSpecular = false;
    typename Model::Record record{};
    const Varying* const pv[3] = {&v[0], &v[1], &v[2]};
    const typename Model::Face face = Model::MakeFace(s.rig, m, true, v[0], v[1], v[2]);
    Model::MakeRecord(t, pv, face, m, true, false, record);
    int covered = 0;
    for (int y = t.minY; y <= t.maxY; ++y)
      for (int x = t.minX & ~3; x <= t.maxX; x += 4) {
        Fragment4 q;
        q.f.Begin(t, m);
        Model::Begin(q.f, &record);
        q.At(x, y);
        int active = 0;
        for (int i = 0; i < 4; ++i) {
          const int64_t sx = int64_t(x + i) * kSubPixel + kSubPixel / 2;
          const int64_t sy = int64_t(y) * kSubPixel + kSubPixel / 2;
          bool inside = true;
          for (int k = 0; k < 3; ++k) inside &= t.a[k] * sx + t.b[k] * sy + t.c[k] >= 0;
          if (inside) active |= 1 << i;
        }
        if (active == 0) continue;
        alignas(16) uint32_t lanes[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(lanes), Model::Shade4(q, s.env, active));
        for (int i = 0; i < 4; ++i) {
          if ((active & (1 << i)) == 0) continue;
          Fragment f{};
          f.Begin(t, m);
          Model::Begin(f, &record);
          f.At(x + i, y);
          ASSERT_EQ(lanes[i], Image::PackRgba8(Model::Shade(f, s.env)))
              << "pixel " << x + i << ", " << y;
          ++covered;
        }
      }
    EXPECT_GT(covered, 20);
  }
}

TEST(Models, FlatShade4GivesFlatShadesBytes) {
  const Setting s;
  ExpectFourLanesGiveTheReferenceBytes<FlatModel>(s, s.plain);
  ExpectFourLanesGiveTheReferenceBytes<FlatModel>(s, s.textured);
}

TEST(Models, GouraudShade4GivesGouraudShadesBytes) {
  const Setting s;
  ExpectFourLanesGiveTheReferenceBytes<GouraudModel>(s, s.plain);
  ExpectFourLanesGiveTheReferenceBytes<GouraudModel>(s, s.textured);
}

TEST(Models, OnlyGouraudLightsVerticesAndOnlyFlatAndGouraudKeepRecords) {
  static_assert(GouraudModel::kLitVertices && !FlatModel::kLitVertices &&
                !PhongModel::kLitVertices && !DepthModel::kLitVertices &&
                !NormalsModel::kLitVertices);
  static_assert(kHasRecord<FlatModel> && kHasRecord<GouraudModel> && !kHasRecord<PhongModel> &&
                !kHasRecord<DepthModel> && !kHasRecord<NormalsModel>);
  // A baked (lightmapped) material is not lit at the vertex and gets no planes.
  const Setting s;
  Texture lightmap = s.texture;
  FrameMaterial baked = s.textured;
  baked.lightmap = &lightmap;
  Varying v = Vertices()[0];
  const color4 before = v.diffuse;
  GouraudModel::LightVertex(s.rig, baked, true, true, v);
  EXPECT_EQ(v.diffuse.r, before.r);
  EXPECT_EQ(v.diffuse.g, before.g);
  EXPECT_FALSE(GouraudModel::ReadsVertices(baked, true));
  EXPECT_TRUE(GouraudModel::ReadsVertices(baked, false));  // textures off: lit
}

}  // namespace
}  // namespace gimbal::detail
