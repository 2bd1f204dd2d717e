// The rasterizer: hand-computed pixels for every light type and material term through the whole
// pipeline, the fill rule, clipping, culling, depth, perspective-correct texturing, orientation
// and thread-count independence.
#include "gimbal/raster/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "gimbal/scene/builtin.hpp"
#include "gimbal/scene/primitives.hpp"
#include "raster/coverage.hpp"

namespace gimbal {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr int kW = 160, kH = 120;
constexpr float kFovX = kPi / 2.0f;  // 90 degrees: xScale = 1

Camera FrontCamera() {
  Camera c;
  c.eye = point3(0, 0, 0);
  c.target = point3(0, 0, 1);
  c.fovX = kFovX;
  c.zNear = 0.5f;
  c.zFar = 100.0f;
  return c;
}

// A w x h quad in the plane z = `distance`, facing the camera at the origin (normal -z).
Scene QuadScene(float w, float h, float distance, const Material& m) {
  Scene s;
  s.meshes.push_back(Plane(w, h, 4, 4, 0));
  s.materials.push_back(m);
  s.instances.push_back(
      {0, matrix4::XRot(-kPi / 2.0f) * matrix4::Translation(point3(0, 0, distance))});
  s.ambient = color4(0, 0, 0, 1);
  return s;
}

RenderOptions Options(Shading shading, int threads = 2) {
  RenderOptions o;
  o.width = kW;
  o.height = kH;
  o.shading = shading;
  o.threads = threads;
  return o;
}

// The view-space point a pixel centre sees on the plane z = distance (the front camera).
point3 PixelOnPlane(int px, int py, float distance) {
  const double xScale = 1.0 / std::tan(0.5 * double(kFovX));
  const double yScale = xScale * double(kW) / double(kH);
  const double xn = (px + 0.5) / kW * 2.0 - 1.0, yn = 1.0 - (py + 0.5) / kH * 2.0;
  return {float(xn / xScale * distance), float(yn / yScale * distance), distance};
}

int Channel(uint32_t p, int c) { return int((p >> (8 * c)) & 0xFFu); }

// Renders `s` from `v` with the scalar tile stage (into `scalar`), then at `level`: it must
// write the same pixels, and with `depth` the same depth buffer. `what` names the case in a
// failure.
void ExpectSimdGivesScalarBytes(SimdLevel level, const Scene& s, const View& v, RenderOptions o,
                                bool depth, const std::string& what, Image& scalar) {
  ImageF depthScalar;
  o.simd = SimdLevel::Scalar;
  Renderer(o).Render(s, v, scalar, depth ? &depthScalar : nullptr);
  o.simd = level;
  Image simd;
  ImageF depthSimd;
  Renderer(o).Render(s, v, simd, depth ? &depthSimd : nullptr);
  ASSERT_EQ(simd.pixels, scalar.pixels) << what << ToString(level);
  if (depth) {
    ASSERT_EQ(depthSimd.data, depthScalar.data) << what << ToString(level);
  }
}

// Tests run once per SIMD level (the raster has no AVX-512 kernel of its own: at that level it
// takes the AVX2 one, which the level's instance checks); a level this CPU lacks is skipped with
// the reason, so that the summary shows it did not run.
class RendererSimd : public testing::TestWithParam<SimdLevel> {
 protected:
  void SetUp() override {
    if (!IsSupported(GetParam()))
      GTEST_SKIP() << "this CPU lacks " << ToString(GetParam()) << ": that level did not run";
  }
};
std::string LevelName(const testing::TestParamInfo<SimdLevel>& p) { return ToString(p.param); }
// Against the scalar reference: the SIMD levels.
INSTANTIATE_TEST_SUITE_P(Levels, RendererSimd,
                         testing::Values(SimdLevel::SSE2, SimdLevel::AVX2, SimdLevel::AVX512),
                         LevelName);
// Against a formula: the scalar reference too.
class RendererAtEveryLevel : public RendererSimd {};
INSTANTIATE_TEST_SUITE_P(Levels, RendererAtEveryLevel,
                         testing::Values(SimdLevel::Scalar, SimdLevel::SSE2, SimdLevel::AVX2,
                                         SimdLevel::AVX512),
                         LevelName);

void ExpectPixel(uint32_t p, double r, double g, double b, int tolerance = 1) {
  EXPECT_NEAR(Channel(p, 0), std::round(std::clamp(r, 0.0, 1.0) * 255.0), tolerance);
  EXPECT_NEAR(Channel(p, 1), std::round(std::clamp(g, 0.0, 1.0) * 255.0), tolerance);
  EXPECT_NEAR(Channel(p, 2), std::round(std::clamp(b, 0.0, 1.0) * 255.0), tolerance);
}

TEST(Renderer, DirectionalLightAmbientEmissiveByHandInEveryShadingModel) {
  Material m;
  m.diffuse = color4(0.6f, 0.4f, 0.2f, 1);
  m.ambient = color4(1.0f, 0.5f, 1.0f, 1);
  m.emissive = color4(0.05f, 0.0f, 0.1f, 1);
  Scene s = QuadScene(20, 20, 5, m);
  s.ambient = color4(0.1f, 0.2f, 0.3f, 1);
  Light l;
  l.direction = point3(0, 0, 1);  // travelling away from the camera onto the quad: N . L = 1
  l.diffuse = color4(0.5f, 1.0f, 1.0f, 1);
  s.lights.push_back(l);
  const double r = 0.05 + 1.0 * 0.1 + 0.6 * 0.5, g = 0.0 + 0.5 * 0.2 + 0.4 * 1.0,
               b = 0.1 + 1.0 * 0.3 + 0.2 * 1.0;
  for (Shading sh : {Shading::Flat, Shading::Gouraud, Shading::Phong}) {
    Renderer renderer(Options(sh));
    Image img;
    renderer.Render(s, MakeView(FrontCamera(), kW, kH), img);
    for (const auto& [x, y] :
         {std::pair{kW / 2, kH / 2}, std::pair{3, 4}, std::pair{kW - 2, kH - 1}})
      ExpectPixel(img.At(x, y), r, g, b);
  }
}

// D3D's formula for a point on the quad (normal -z, eye at the origin), in double precision.
struct HandLight {
  double r = 0, g = 0, b = 0;
};
HandLight PointOrSpotByHand(const Light& l, const point3& p, const Material& m) {
  const double dx = l.position.x - p.x, dy = l.position.y - p.y, dz = l.position.z - p.z;
  const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double Lx = dx / d, Ly = dy / d, Lz = dz / d;
  double scale = 1.0 / (l.attenuation0 + l.attenuation1 * d + l.attenuation2 * d * d);
  if (l.type == LightType::Spot) {
    const double al = std::sqrt(double(l.direction * l.direction));
    const double rho = -(l.direction.x * Lx + l.direction.y * Ly + l.direction.z * Lz) / al;
    const double ct = std::cos(l.theta / 2.0), cp = std::cos(l.phi / 2.0);
    if (rho <= cp)
      scale = 0;
    else if (rho <= ct)
      scale *= std::pow((rho - cp) / (ct - cp), double(l.falloff));
  }
  const double nDotL = -Lz;
  HandLight h;
  if (nDotL > 0) {
    h.r = m.diffuse.r * l.diffuse.r * nDotL * scale;
    h.g = m.diffuse.g * l.diffuse.g * nDotL * scale;
    h.b = m.diffuse.b * l.diffuse.b * nDotL * scale;
    // Specular, local viewer: H = normalize(normalize(-p) + L).
    const double pl = std::sqrt(double(p * p));
    double hx = -p.x / pl + Lx, hy = -p.y / pl + Ly, hz = -p.z / pl + Lz;
    const double hl = std::sqrt(hx * hx + hy * hy + hz * hz);
    const double nDotH = -hz / hl;
    if (nDotH > 0 && m.power > 0) {
      const double sp = std::pow(nDotH, double(m.power)) * scale;
      h.r += m.specular.r * l.specular.r * sp;
      h.g += m.specular.g * l.specular.g * sp;
      h.b += m.specular.b * l.specular.b * sp;
    }
  }
  return h;
}

TEST(Renderer, PointAndSpotLightsWithSpecularByHandPerPixel) {
  Material m;
  m.diffuse = color4(0.7f, 0.7f, 0.7f, 1);
  m.ambient = color4(0, 0, 0, 1);
  m.specular = color4(0.5f, 0.5f, 0.5f, 1);
  m.power = 12.0f;
  Scene s = QuadScene(20, 20, 6, m);
  Light point;
  point.type = LightType::Point;
  point.position = point3(1.0f, 0.5f, 3.0f);
  point.diffuse = color4(1, 0.8f, 0.6f, 1);
  point.specular = color4(1, 1, 1, 1);
  point.attenuation0 = 0.2f;
  point.attenuation1 = 0.1f;
  point.attenuation2 = 0.05f;
  Light spot;
  spot.type = LightType::Spot;
  spot.position = point3(-2.0f, 0.0f, 2.0f);
  spot.direction = point3(0.3f, -0.2f, 1.0f);
  spot.diffuse = color4(0.6f, 0.6f, 1.0f, 1);
  spot.specular = color4(0, 0, 0, 1);
  spot.theta = 0.5f;
  spot.phi = 1.1f;
  spot.falloff = 1.5f;
  for (const Light& l : {point, spot}) {
    s.lights = {l};
    Renderer renderer(Options(Shading::Phong));
    Image img;
    renderer.Render(s, MakeView(FrontCamera(), kW, kH), img);
    int checked = 0;
    for (int y = 2; y < kH; y += 9)
      for (int x = 3; x < kW; x += 11) {
        const HandLight h = PointOrSpotByHand(l, PixelOnPlane(x, y, 6), m);
        SCOPED_TRACE(testing::Message() << "pixel " << x << "," << y);
        ExpectPixel(img.At(x, y), h.r, h.g, h.b, 2);
        ++checked;
      }
    EXPECT_GT(checked, 100);
  }
}

TEST(Renderer, GouraudLightsVerticesAndPhongLightsPixels) {
  // A point light close to a coarse quad: per-pixel lighting peaks under the light, per-vertex
  // lighting cannot (the vertices are far from it), so the two differ there.
  Material m;
  m.ambient = color4(0, 0, 0, 1);
  Scene s;
  s.meshes.push_back(Plane(20, 20, 1, 1, 0));
  s.materials.push_back(m);
  s.instances.push_back({0, matrix4::XRot(-kPi / 2.0f) * matrix4::Translation(point3(0, 0, 6))});
  s.ambient = color4(0, 0, 0, 1);
  Light l;
  l.type = LightType::Point;
  l.position = point3(0, 0, 5);
  l.attenuation0 = 0.0f;
  l.attenuation2 = 1.0f;
  s.lights.push_back(l);
  Image gouraud, phong;
  Renderer(Options(Shading::Gouraud)).Render(s, MakeView(FrontCamera(), kW, kH), gouraud);
  Renderer(Options(Shading::Phong)).Render(s, MakeView(FrontCamera(), kW, kH), phong);
  const uint32_t c = phong.At(kW / 2, kH / 2);
  EXPECT_GE(Channel(c, 0), 200);  // 0.8 * 1 / 1^2 = 0.8 under the light
  EXPECT_LE(Channel(gouraud.At(kW / 2, kH / 2), 0), 5);
}

TEST(Renderer, VertexColoursAreTheDiffuseColourInEveryModel) {
  // Two quads of one material side by side, the left with a random colour at every vertex, the
  // right with none, lit head-on by a directional light (N.L = 1, no ambient or specular): the
  // left shows its vertex colours (Direct3D's D3DMCS_COLOR1), interpolated by Gouraud and Phong
  // and averaged per triangle by flat shading; the right keeps the material's diffuse colour.
  constexpr float kDistance = 6.0f;
  Material m;
  m.diffuse = color4(0.3f, 0.3f, 0.3f, 1.0f);
  Scene s;
  s.materials.push_back(m);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  Mesh coloured = Plane(4.0f, 6.0f, 2, 2, 0);
  for (size_t i = 0; i < coloured.positions.size(); ++i)
    coloured.colors.push_back(color4(unit(rng), unit(rng), unit(rng), 1.0f));
  s.meshes.push_back(coloured);
  s.meshes.push_back(Plane(4.0f, 6.0f, 2, 2, 0));
  const matrix4 faceCamera = matrix4::XRot(-kPi / 2.0f);
  s.instances.push_back({0, faceCamera * matrix4::Translation(point3(-2.1f, 0, kDistance))});
  s.instances.push_back({1, faceCamera * matrix4::Translation(point3(2.1f, 0, kDistance))});
  s.ambient = color4(0, 0, 0, 1);
  Light l;
  l.direction = point3(0, 0, 1);
  s.lights.push_back(l);
  const View v = MakeView(FrontCamera(), kW, kH);

  for (Shading shading : {Shading::Flat, Shading::Gouraud, Shading::Phong}) {
    Image img;
    Renderer(Options(shading)).Render(s, v, img);
    int checked[2] = {0, 0}, wrong = 0;
    for (int py = 0; py < kH; ++py) {
      for (int px = 0; px < kW; ++px) {
        const point3 p = PixelOnPlane(px, py, kDistance);
        for (size_t inst = 0; inst < 2; ++inst) {
          const Mesh& mesh = s.meshes[inst];
          const matrix4& world = s.instances[inst].world;
          for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
            const uint32_t i[3] = {mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]};
            point3 q[3];
            for (int k = 0; k < 3; ++k) q[k] = mesh.positions[i[k]] * world;
            // Barycentrics in the plane of the quad (x, y; z is constant), kept clear of edges.
            const double d = double(q[1].x - q[0].x) * (q[2].y - q[0].y) -
                             double(q[2].x - q[0].x) * (q[1].y - q[0].y);
            const double b1 = (double(p.x - q[0].x) * (q[2].y - q[0].y) -
                               double(q[2].x - q[0].x) * (p.y - q[0].y)) /
                              d;
            const double b2 = (double(q[1].x - q[0].x) * (p.y - q[0].y) -
                               double(p.x - q[0].x) * (q[1].y - q[0].y)) /
                              d;
            const double b[3] = {1.0 - b1 - b2, b1, b2};
            if (b[0] < 0.02 || b[1] < 0.02 || b[2] < 0.02) continue;
            double expected[3];
            for (int c = 0; c < 3; ++c) {
              if (mesh.colors.empty()) {
                expected[c] = 0.3;
                continue;
              }
              auto channel = [&](int k) { return double((&mesh.colors[i[k]].r)[c]); };
              expected[c] = shading == Shading::Flat
                                ? (channel(0) + channel(1) + channel(2)) / 3.0
                                : b[0] * channel(0) + b[1] * channel(1) + b[2] * channel(2);
            }
            const uint32_t got = img.At(px, py);
            bool ok = true;
            for (int c = 0; c < 3; ++c)
              ok = ok && std::abs(Channel(got, c) - std::round(expected[c] * 255.0)) <= 2.0;
            if (!ok && wrong++ < 5)
              ADD_FAILURE() << "shading " << int(shading) << ", pixel (" << px << ", " << py
                            << ") of quad " << inst << ": got " << Channel(got, 0) << " "
                            << Channel(got, 1) << " " << Channel(got, 2) << ", expected "
                            << expected[0] * 255.0 << " " << expected[1] * 255.0 << " "
                            << expected[2] * 255.0;
            ++checked[inst];
          }
        }
      }
    }
    EXPECT_EQ(wrong, 0) << "shading " << int(shading);
    EXPECT_GT(checked[0], 1000) << "shading " << int(shading);
    EXPECT_GT(checked[1], 1000) << "shading " << int(shading);
  }
}

TEST(Renderer, FillRuleCoversEveryPixelOnceAcrossSharedEdges) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jitter(-0.37f, 0.37f);
  // A fan of thin triangles around a shared centre with vertices at sub-pixel positions, and a
  // finely divided grid: inside, every pixel is covered exactly once.
  for (int round = 0; round < 8; ++round) {
    Mesh fan;
    const int spokes = 24 + round * 9;
    const point3 centre(jitter(rng), jitter(rng), 5.0f);
    fan.positions.push_back(centre);
    for (int i = 0; i < spokes; ++i) {
      const float a = 2.0f * kPi * float(i) / float(spokes) + jitter(rng) * 0.1f;
      fan.positions.push_back(point3(3.1f * std::cos(a), 2.2f * std::sin(a), 5.0f));
    }
    for (int i = 0; i < spokes; ++i)  // drawn with culling off: the winding does not matter
      fan.indices.insert(fan.indices.end(), {0u, uint32_t(1 + (i + 1) % spokes), uint32_t(1 + i)});
    Scene s;
    s.meshes.push_back(std::move(fan));
    s.meshes.push_back(Plane(6.3f, 4.7f, 13 + round, 11 + round, 0));
    s.instances.push_back({0, matrix4::Identity});
    for (int pass = 0; pass < 2; ++pass) {
      Scene one;
      one.meshes.push_back(s.meshes[size_t(pass)]);
      one.instances.push_back(
          {0, pass == 0 ? matrix4::Identity
                        : matrix4::XRot(-kPi / 2.0f) * matrix4::ZRot(jitter(rng)) *
                              matrix4::Translation(point3(jitter(rng), jitter(rng), 5.0f))});
      RenderOptions o = Options(Shading::Gouraud);
      o.cull = CullMode::None;
      const std::vector<uint16_t> cover =
          detail::CountCoverage(o, one, MakeView(FrontCamera(), kW, kH));
      size_t ones = 0;
      for (const uint16_t c : cover) {
        ASSERT_LE(c, 1) << "a pixel drawn twice (round " << round << ", pass " << pass << ")";
        ones += c;
      }
      EXPECT_GT(ones, size_t(kW * kH / 4));
      // Inside the shape (away from its outline) nothing is missing: the centre region.
      for (int y = kH / 2 - 10; y < kH / 2 + 10; ++y)
        for (int x = kW / 2 - 10; x < kW / 2 + 10; ++x)
          ASSERT_EQ(cover[size_t(y) * kW + size_t(x)], 1) << "a crack at " << x << "," << y;
    }
  }
}

TEST(Renderer, FillRuleOnEdgesThroughPixelCentres) {
  // A grid whose vertices sit exactly on pixel centres, split by diagonals: its horizontal,
  // vertical and diagonal edges all pass through pixel centres, where only the top-left rule
  // decides who draws. Each pixel of the grid's interior is drawn exactly once.
  const float d = 5.0f;
  const double yScale = double(kW) / double(kH);
  auto at = [&](double sx, double sy) {
    return point3(float((sx / (kW / 2.0) - 1.0) * d), float((1.0 - sy / (kH / 2.0)) * d / yScale),
                  d);
  };
  const double x0 = 30.5, y0 = 10.5;
  // Small cells, and one big cell whose triangles take the large-triangle raster path.
  for (const auto& [n, cell] : {std::pair{10, 6}, std::pair{1, 100}})
    for (int flip = 0; flip < 2; ++flip) {
      Mesh grid;
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) grid.positions.push_back(at(x0 + i * cell, y0 + j * cell));
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1),
                         e = c + 1;
          if ((i + j + flip) % 2 == 0) {
            grid.indices.insert(grid.indices.end(), {a, b, e, a, e, c});
          } else {
            grid.indices.insert(grid.indices.end(), {a, b, c, b, e, c});
          }
        }
      Scene s;
      s.meshes.push_back(grid);
      s.instances.push_back({0, matrix4::Identity});
      RenderOptions o = Options(Shading::Gouraud);
      o.cull = CullMode::None;
      const auto cover = detail::CountCoverage(o, s, MakeView(FrontCamera(), kW, kH));
      // And drawn (the tile stage's own raster paths): white where covered.
      Material white;
      white.emissive = color4(1, 1, 1, 1);
      s.materials.push_back(white);
      s.meshes[0].ranges = {{0, uint32_t(s.meshes[0].indices.size()), 0}};
      Image img;
      Renderer(o).Render(s, MakeView(FrontCamera(), kW, kH), img);
      // Covered: centres x in [x0, x0 + n * cell), y likewise (left and top edges in, right and
      // bottom out).
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
          const bool inside =
              x + 0.5 >= x0 && x + 0.5 < x0 + n * cell && y + 0.5 >= y0 && y + 0.5 < y0 + n * cell;
          ASSERT_EQ(cover[size_t(y) * kW + size_t(x)], inside ? 1 : 0) << x << "," << y;
          ASSERT_EQ(Channel(img.At(x, y), 0), inside ? 255 : 0) << x << "," << y;
        }
    }
}

TEST(Renderer, ClosedMeshCoversItsSilhouetteOnceFrontAndTwiceWithoutCulling) {
  Scene s;
  s.meshes.push_back(Sphere(1.0f, 37, 23, 0));
  s.meshes.push_back(Torus(1.0f, 0.4f, 41, 17, 0));
  // Over 30K triangles: several setup chunks, each transforming the vertices it uses itself, so
  // edges shared across chunks must still meet exactly.
  s.meshes.push_back(Sphere(1.0f, 181, 97, 0));
  ASSERT_GT(s.meshes[2].indices.size() / 3, 30000u);
  for (int mesh = 0; mesh < 3; ++mesh) {
    Scene one;
    one.meshes.push_back(s.meshes[size_t(mesh)]);
    one.instances.push_back(
        {0, matrix4::XRot(0.7f) * matrix4::Translation(point3(0.1f, -0.05f, 3.3f))});
    RenderOptions front = Options(Shading::Gouraud);
    RenderOptions both = front;
    both.cull = CullMode::None;
    const View v = MakeView(FrontCamera(), kW, kH);
    const auto a = detail::CountCoverage(front, one, v);
    const auto b = detail::CountCoverage(both, one, v);
    size_t covered = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      if (mesh != 1) {  // convex: one front face and one back face per pixel
        ASSERT_LE(a[i], 1);
        ASSERT_EQ(b[i], 2 * a[i]);
      } else {  // the torus: an even count everywhere, front faces half of it
        ASSERT_EQ(b[i] % 2, 0);
        ASSERT_EQ(b[i], 2 * a[i]);
      }
      covered += a[i] > 0;
    }
    EXPECT_GT(covered, 1000u);
  }
}

TEST(Renderer, ARendererFollowsIndicesChangedBetweenFrames) {
  // The setup chunks keep the vertex lists they built from a mesh's indices across frames; new
  // indices of the same count must still be drawn as they are.
  Scene s;
  s.meshes.push_back(Sphere(1.0f, 121, 61, 0));
  s.instances.push_back({0, matrix4::Translation(point3(0.2f, 0.0f, 3.5f))});
  const View v = MakeView(FrontCamera(), kW, kH);
  Renderer kept(Options(Shading::Gouraud));
  Image before, after, fresh;
  kept.Render(s, v, before);
  // Reverse every triangle in the second half, then move the first half's onto other vertices.
  std::vector<uint32_t>& idx = s.meshes[0].indices;
  for (size_t t = idx.size() / 6; t < idx.size() / 3; ++t)
    std::swap(idx[t * 3 + 1], idx[t * 3 + 2]);
  const auto n = static_cast<uint32_t>(s.meshes[0].positions.size());
  for (size_t i = 0; i < idx.size() / 2; ++i) idx[i] = (idx[i] + 7) % n;
  kept.Render(s, v, after);
  Renderer(Options(Shading::Gouraud)).Render(s, v, fresh);
  EXPECT_NE(before.pixels, after.pixels);
  EXPECT_EQ(after.pixels, fresh.pixels);
  // And an index out of range drops its triangle, as on a first frame.
  idx[idx.size() - 1] = n + 5;
  kept.Render(s, v, after);
  Renderer(Options(Shading::Gouraud)).Render(s, v, fresh);
  EXPECT_EQ(after.pixels, fresh.pixels);
}

TEST(Renderer, CameraInsideABoxSeesWallsEverywhere) {
  Scene s;
  s.meshes.push_back(Box(point3(5, 5, 5), 0));
  s.instances.push_back({0, matrix4::Identity});
  Light l;
  l.type = LightType::Point;
  s.lights.push_back(l);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 12; ++i) {
    Camera c = FrontCamera();
    c.eye = point3(u(rng) * 4.0f, u(rng) * 4.0f, u(rng) * 4.0f);
    c.target = c.eye + point3(u(rng), u(rng), u(rng));
    c.zNear = 0.05f;
    RenderOptions o = Options(Shading::Gouraud);
    o.cull = CullMode::CW;  // seen from inside, the outward faces are counter-clockwise
    o.background = color4(1, 0, 1, 1);
    Image img;
    Renderer(o).Render(s, MakeView(c, kW, kH), img);
    const uint32_t magenta = Image::PackRgba8(o.background);
    for (const uint32_t p : img.pixels) ASSERT_NE(p, magenta) << "a leak, camera " << i;
  }
}

TEST(Renderer, FloorCrossingTheNearPlaneIsClippedNotLost) {
  // A floor from behind the camera to far ahead: every row below the horizon is floor, every row
  // above it is background, and the near-plane clipping leaves no holes.
  Scene s;
  s.meshes.push_back(Plane(400, 400, 2, 2, 0));
  s.instances.push_back({0, matrix4::Translation(point3(0, -1, 0))});
  Light l;
  l.direction = point3(0, -1, 0);
  s.lights.push_back(l);
  RenderOptions o = Options(Shading::Gouraud);
  o.background = color4(1, 0, 1, 1);
  Image img;
  RenderStats stats;
  Renderer renderer(o);
  renderer.Render(s, MakeView(FrontCamera(), kW, kH), img, nullptr, &stats);
  EXPECT_GT(stats.trianglesClipped, 0u);
  const uint32_t magenta = Image::PackRgba8(o.background);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      if (y < kH / 2) {
        ASSERT_EQ(img.At(x, y), magenta) << x << "," << y;
      }
      if (y > kH / 2 + 1) {
        ASSERT_NE(img.At(x, y), magenta) << x << "," << y;
      }
    }
}

TEST(Renderer, CullModesFollowScreenWinding) {
  Mesh tri;
  tri.positions = {point3(-1, -1, 4), point3(0, 1, 4), point3(1, -1, 4)};  // clockwise on screen
  tri.indices = {0, 1, 2};
  Scene s;
  s.meshes.push_back(tri);
  s.instances.push_back({0, matrix4::Identity});
  const View v = MakeView(FrontCamera(), kW, kH);
  auto drawn = [&](CullMode mode, bool reversed) {
    Scene t = s;
    if (reversed) std::swap(t.meshes[0].indices[1], t.meshes[0].indices[2]);
    RenderOptions o = Options(Shading::Gouraud);
    o.cull = mode;
    const auto cover = detail::CountCoverage(o, t, v);
    return cover[size_t(kH / 2) * kW + kW / 2] == 1;
  };
  EXPECT_TRUE(drawn(CullMode::CCW, false));
  EXPECT_FALSE(drawn(CullMode::CW, false));
  EXPECT_TRUE(drawn(CullMode::None, false));
  EXPECT_FALSE(drawn(CullMode::CCW, true));
  EXPECT_TRUE(drawn(CullMode::CW, true));
  EXPECT_TRUE(drawn(CullMode::None, true));
}

TEST(Renderer, DepthTestKeepsTheNearestWhateverTheOrderAndWritesD3DDepth) {
  Material red, green;
  red.emissive = color4(1, 0, 0, 1);
  green.emissive = color4(0, 1, 0, 1);
  for (int order = 0; order < 2; ++order) {
    Scene s;
    s.meshes.push_back(Plane(4, 4, 1, 1, 0));
    s.meshes.push_back(Plane(4, 4, 1, 1, 1));
    s.materials = {red, green};
    const matrix4 face = matrix4::XRot(-kPi / 2.0f);
    const Instance nearQuad{0, face * matrix4::Translation(point3(0, 0, 3))};
    const Instance farQuad{1, face * matrix4::Translation(point3(0, 0, 7))};
    s.instances = order == 0 ? std::vector<Instance>{nearQuad, farQuad}
                             : std::vector<Instance>{farQuad, nearQuad};
    s.ambient = color4(0, 0, 0, 1);
    Image img;
    ImageF depth;
    Renderer(Options(Shading::Gouraud)).Render(s, MakeView(FrontCamera(), kW, kH), img, &depth);
    ExpectPixel(img.At(kW / 2, kH / 2), 1, 0, 0);
    const double zn = 0.5, zf = 100.0, z = 3.0;
    EXPECT_NEAR(depth.At(kW / 2, kH / 2), zf / (zf - zn) - zn * zf / ((zf - zn) * z), 1e-5);
    EXPECT_EQ(depth.At(0, 0), 1.0f);  // nothing drawn there
  }
}

TEST_P(RendererAtEveryLevel, WithoutTheDepthTestTheLastTriangleDrawnCovers) {
  // A near red quad and a far green one, both covering the centre: with the depth test off the
  // one drawn last shows, whichever is nearer, in every shading model (flat and Gouraud take
  // AVX2's plain path, the others the visibility buffer's), also when the near one is a cut-out
  // whose holes show what was drawn before. The depth output is 0 where anything was drawn.
  Texture holes;
  holes.levels.resize(1);
  holes.levels[0].width = 2;
  holes.levels[0].height = 1;
  holes.levels[0].texels = {0x000000FFu, 0xFFFFFFFFu};  // transparent red, opaque white
  holes.wrapU = holes.wrapV = WrapMode::Clamp;
  holes.BuildMips();
  Material red, green;
  red.emissive = color4(1, 0, 0, 1);
  green.emissive = color4(0, 1, 0, 1);
  for (int cutOut = 0; cutOut < 2; ++cutOut) {
    if (cutOut == 1) {
      red.emissive = color4(1, 1, 1, 1);
      red.diffuseTexture = 0;
      red.alphaTest = true;
    }
    for (int order = 0; order < 2; ++order) {
      Scene s;
      s.textures.push_back(holes);
      s.meshes.push_back(Plane(8, 8, 1, 1, 0));
      s.meshes.push_back(Plane(12, 12, 1, 1, 1));
      s.materials = {red, green};
      const matrix4 face = matrix4::XRot(-kPi / 2.0f);
      const Instance nearQuad{0, face * matrix4::Translation(point3(0, 0, 4))};
      const Instance farQuad{1, face * matrix4::Translation(point3(0, 0, 7))};
      s.instances = order == 0 ? std::vector<Instance>{nearQuad, farQuad}
                               : std::vector<Instance>{farQuad, nearQuad};
      s.ambient = color4(0, 0, 0, 1);
      for (Shading sh : {Shading::Flat, Shading::Gouraud, Shading::Phong}) {
        RenderOptions o = Options(sh);
        o.simd = GetParam();
        o.depthTest = false;
        Image img;
        ImageF depth;
        Renderer(o).Render(s, MakeView(FrontCamera(), kW, kH), img, &depth);
        const std::string what = "cut-out " + std::to_string(cutOut) + ", order " +
                                 std::to_string(order) + ", shading " + std::to_string(int(sh));
        SCOPED_TRACE(what);
        // The far quad covers columns 12 to 148, the near one the whole view; the cut-out's
        // texture is opaque white right of u = 3/4 (x = 140), transparent left of 1/4 (x = 20).
        const uint32_t centre = img.At(140, kH / 2);
        if (order == 0) {
          ExpectPixel(centre, 0, 1, 0);  // far, drawn last, over near
        } else {
          ExpectPixel(centre, 1, cutOut == 1 ? 1 : 0, cutOut == 1 ? 1 : 0);
        }
        // Left of the centre the cut-out is transparent: the far quad drawn first shows through.
        if (cutOut == 1 || order == 0) ExpectPixel(img.At(20, kH / 2), 0, 1, 0);
        EXPECT_EQ(depth.At(kW / 2, kH / 2), 0.0f);
        if (cutOut == 0) {
          EXPECT_EQ(depth.At(0, 0), 0.0f);  // the near quad covers the corner
        } else {
          EXPECT_EQ(depth.At(0, 0), 1.0f);  // the cut-out's hole, nothing else there
        }
      }
    }
  }
}

TEST(Renderer, WithoutTheDepthTestSubmissionOrderHoldsAcrossChunksAndThreads) {
  // One mesh of a near plane of 2 x 96 x 96 triangles (more than one setup chunk's worth)
  // followed by a far one: the far plane covers the near one everywhere it reaches, for any
  // thread count; with the depth test on, the near one does.
  Mesh nearPlane = Plane(8, 8, 96, 96, 0), farPlane = Plane(4, 4, 3, 3, 1);
  ASSERT_GT(nearPlane.TriangleCount(), size_t(8192));
  Mesh both = nearPlane;
  const matrix4 nearAt = matrix4::XRot(-kPi / 2.0f) * matrix4::Translation(point3(0, 0, 4));
  const matrix4 farAt = matrix4::XRot(-kPi / 2.0f) * matrix4::Translation(point3(0, 0, 7));
  for (point3& p : both.positions) p = p * nearAt;
  for (point3& n : both.normals) n = point3(0, 0, -1);
  const auto base = static_cast<uint32_t>(both.positions.size());
  for (const point3& p : farPlane.positions) both.positions.push_back(p * farAt);
  for (size_t i = 0; i < farPlane.positions.size(); ++i) both.normals.push_back(point3(0, 0, -1));
  both.uv0.insert(both.uv0.end(), farPlane.uv0.begin(), farPlane.uv0.end());
  both.uv1.clear();
  const auto firstFar = static_cast<uint32_t>(both.TriangleCount());
  for (uint32_t i : farPlane.indices) both.indices.push_back(base + i);
  both.ranges = {{0, firstFar * 3, 0},
                 {firstFar * 3, static_cast<uint32_t>(farPlane.indices.size()), 1}};
  Material red, green;
  red.emissive = color4(1, 0, 0, 1);
  green.emissive = color4(0, 1, 0, 1);
  Scene s;
  s.meshes.push_back(both);
  s.materials = {red, green};
  s.instances.push_back({0, matrix4::Identity});
  s.ambient = color4(0, 0, 0, 1);
  for (int threads : {1, 3}) {
    for (bool depthTest : {false, true}) {
      RenderOptions o = Options(Shading::Gouraud, threads);
      o.depthTest = depthTest;
      Image img;
      Renderer(o).Render(s, MakeView(FrontCamera(), kW, kH), img);
      SCOPED_TRACE("threads " + std::to_string(threads) + ", depth test " +
                   std::to_string(int(depthTest)));
      ExpectPixel(img.At(kW / 2, kH / 2), depthTest ? 1 : 0, depthTest ? 0 : 1, 0);
      ExpectPixel(img.At(2, 2), 1, 0, 0);  // the near plane alone
    }
  }
}

TEST(Renderer, TexturesArePerspectiveCorrect) {
  // A floor textured with a gradient along its depth: the red channel reads back v, which must
  // match the ray-plane intersection (screen-linear interpolation would be off by far more).
  Texture t;
  t.name = "gradient";
  t.levels.resize(1);
  t.levels[0].width = 1;
  t.levels[0].height = 256;
  for (uint32_t i = 0; i < 256; ++i) t.levels[0].texels.push_back(0xFF000000u | i);
  t.wrapU = t.wrapV = WrapMode::Clamp;
  t.BuildMips();
  Material m;
  m.diffuse = color4(0, 0, 0, 1);
  m.ambient = color4(1, 1, 1, 1);
  m.diffuseTexture = 0;
  Scene s;
  s.textures.push_back(t);
  s.materials.push_back(m);
  const float depthOfFloor = 40.0f;
  s.meshes.push_back(Plane(40, depthOfFloor, 1, 1, 0));
  s.instances.push_back({0, matrix4::Translation(point3(0, -1, depthOfFloor / 2 + 1))});
  s.ambient = color4(1, 1, 1, 1);
  for (Shading sh : {Shading::Gouraud, Shading::Phong, Shading::Flat}) {
    Image img;
    Renderer(Options(sh)).Render(s, MakeView(FrontCamera(), kW, kH), img);
    int checked = 0;
    for (int y = kH / 2 + 1; y < kH; ++y) {
      // The pixel's ray meets y = -1 at view depth z; v runs from the far edge (z = 41) to the
      // near one (z = 1).
      const point3 p = PixelOnPlane(kW / 2, y, 1.0f);
      const double z = -1.0 / p.y;
      const double v = 1.0 - (z - 1.0) / depthOfFloor;
      if (v < 0.03 || v > 0.97) continue;
      const double expected = v * 256.0 - 0.5;
      EXPECT_NEAR(Channel(img.At(kW / 2, y), 0), expected, 2.5) << "row " << y;
      ++checked;
    }
    EXPECT_GT(checked, 25);
  }
}

TEST(Renderer, CutOutTexturesDropTransparentTexelsBeforeTheDepthTest) {
  // A near quad whose texture is transparent on its left half, over a far green quad: the left
  // shows the far quad through the holes, the right the near quad.
  Texture t;
  t.levels.resize(1);
  t.levels[0].width = 2;
  t.levels[0].height = 1;
  t.levels[0].texels = {0x000000FFu, 0xFFFFFFFFu};  // transparent red, opaque white
  t.wrapU = t.wrapV = WrapMode::Clamp;
  t.BuildMips();
  Material cut, green;
  cut.emissive = color4(1, 1, 1, 1);
  cut.diffuseTexture = 0;
  cut.alphaTest = true;
  green.emissive = color4(0, 1, 0, 1);
  Scene s;
  s.textures.push_back(t);
  s.materials = {cut, green};
  s.meshes.push_back(Plane(8, 8, 1, 1, 0));  // spans the view: u = 0 at the left edge
  s.meshes.push_back(Plane(60, 60, 1, 1, 1));
  const matrix4 face = matrix4::XRot(-kPi / 2.0f);
  s.instances.push_back({0, face * matrix4::Translation(point3(0, 0, 4))});
  s.instances.push_back({1, face * matrix4::Translation(point3(0, 0, 9))});
  s.ambient = color4(0, 0, 0, 1);
  for (bool reference : {false, true}) {
    RenderOptions o = Options(Shading::Gouraud);
    if (reference) o.simd = SimdLevel::Scalar;
    Image img;
    Renderer(o).Render(s, MakeView(FrontCamera(), kW, kH), img);
    ExpectPixel(img.At(kW / 8, kH / 2), 0, 1, 0);       // through the hole
    ExpectPixel(img.At(kW - kW / 8, kH / 2), 1, 1, 1);  // the opaque texel
  }
}

TEST_P(RendererAtEveryLevel, LightmapsModulateTheTextureInBytes) {
  // One-texel texture and lightmap: every pixel is round(c * l / 255) + emissive, saturated, per
  // channel, with the texture's alpha, at every SIMD level.
  auto solid = [](uint32_t texel) {
    Texture t;
    t.levels.resize(1);
    t.levels[0].width = t.levels[0].height = 1;
    t.levels[0].texels = {texel};
    t.BuildMips();
    return t;
  };
  Material m;
  m.diffuseTexture = 0;
  m.lightmap = 1;
  m.emissive = color4(0, 0, 40.0f / 255.0f, 1);
  Scene s = QuadScene(8, 8, 4, m);
  s.meshes[0].uv1 = s.meshes[0].uv0;
  s.textures = {solid(0), solid(0)};
  {
    const SimdLevel level = GetParam();
    RenderOptions o = Options(Shading::Gouraud);
    o.simd = level;
    Renderer r(o);
    for (uint32_t c = 0; c < 256; c += 15) {
      for (uint32_t l = 0; l < 256; l += 17) {
        s.textures[0] = solid(0x80000000u | (c << 16) | ((255 - c) << 8) | c);
        s.textures[1] = solid(0xFF000000u | (l << 16) | (l << 8) | (255 - l));
        Image img;
        r.Render(s, MakeView(FrontCamera(), kW, kH), img);
        auto mod = [](uint32_t a, uint32_t b) {
          return uint32_t(std::lround(double(a) * double(b) / 255.0));
        };
        const uint32_t want = 0x80000000u | (std::min(255u, mod(c, l) + 40u) << 16) |
                              (mod(255 - c, l) << 8) | mod(c, 255 - l);
        ASSERT_EQ(img.At(kW / 2, kH / 2), want) << ToString(level) << " c " << c << " l " << l;
      }
    }
  }
}

TEST(Renderer, ImageOrientationMatchesTheWorld) {
  Material white;
  white.emissive = color4(1, 1, 1, 1);
  Scene s;
  s.meshes.push_back(Sphere(0.5f, 16, 8, 0));
  s.materials.push_back(white);
  s.instances.push_back({0, matrix4::Translation(point3(2.5f, 1.5f, 6))});  // right, up
  Image img;
  Renderer(Options(Shading::Gouraud)).Render(s, MakeView(FrontCamera(), kW, kH), img);
  size_t upperRight = 0, elsewhere = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      if (Channel(img.At(x, y), 0) > 128) (x >= kW / 2 && y < kH / 2 ? upperRight : elsewhere)++;
  EXPECT_GT(upperRight, 50u);
  EXPECT_EQ(elsewhere, 0u);
}

TEST(Renderer, SameImageForAnyThreadCount) {
  const Scene s = MakeBuiltinScene("showcase");
  for (Shading sh :
       {Shading::Flat, Shading::Gouraud, Shading::Phong, Shading::Depth, Shading::Normals}) {
    RenderOptions o = Options(sh, 1);
    o.width = 333;  // not a multiple of the tile size
    o.height = 197;
    // Two views, so that a frame that failed to write some vertex or triangle would show the
    // other view's.
    Camera moved = s.cameras.front();
    moved.eye = moved.eye + (moved.target - moved.eye) * 0.25f;
    const View v[2] = {MakeView(s.cameras.front(), o.width, o.height),
                       MakeView(moved, o.width, o.height)};
    Image one[2], other;
    for (int k = 0; k < 2; ++k) Renderer(o).Render(s, v[k], one[k]);
    ASSERT_NE(one[0].pixels, one[1].pixels);
    for (int threads : {2, 3}) {
      o.threads = threads;
      Renderer r(o);
      // Every frame of a renderer is as a new one draws it, with plain stores and with
      // streaming ones (its first frames try both).
      bool streamed[2] = {false, false};
      for (int frame = 0; frame < 6; ++frame) {
        RenderStats stats;
        r.Render(s, v[frame % 2], other, nullptr, &stats);
        ASSERT_EQ(one[frame % 2].pixels, other.pixels)
            << int(sh) << " with " << threads << " threads, frame " << frame;
        streamed[stats.streamingStores ? 1 : 0] = true;
      }
      EXPECT_TRUE(streamed[0] && streamed[1]);
    }
  }
}

TEST_P(RendererSimd, WithoutTheDepthTestSimdTilesGiveTheScalarReferenceBytes) {
  // The showcase, textured with cut-outs, without culling (back faces drawn over front ones)
  // and with the depth test off: every tile path draws in submission order, the same bytes.
  Scene s = MakeBuiltinScene("showcase");
  Texture checker;
  checker.levels.resize(1);
  checker.levels[0].width = 64;
  checker.levels[0].height = 32;
  for (uint32_t i = 0; i < 64 * 32; ++i)
    checker.levels[0].texels.push_back((i % 4 == 1 ? 0x40000000u : 0xFF000000u) | (i * 0x0705F3u));
  checker.BuildMips();
  s.textures.push_back(checker);
  for (size_t i = 0; i < s.materials.size(); ++i) {
    if (i % 2 == 0) s.materials[i].diffuseTexture = static_cast<int>(s.textures.size()) - 1;
    s.materials[i].alphaTest = i % 4 == 0;
  }
  for (Mesh& m : s.meshes)
    for (uv2& uv : m.uv0) uv = {uv.u * 9.0f, uv.v * 7.0f};
  for (Shading sh : {Shading::Flat, Shading::Gouraud, Shading::Phong, Shading::Normals}) {
    for (bool textures : {true, false}) {
      RenderOptions o = Options(sh, 2);
      o.width = 301;
      o.height = 163;
      o.textures = textures;
      o.cull = CullMode::None;
      o.depthTest = false;
      Image scalar;
      ExpectSimdGivesScalarBytes(GetParam(), s, MakeView(s.cameras.front(), o.width, o.height), o,
                                 true,
                                 "shading " + std::to_string(int(sh)) + ", textures " +
                                     std::to_string(int(textures)) + ", ",
                                 scalar);
      // And unlike the z-buffered image: back faces and far triangles drawn later show.
      RenderOptions z = o;
      z.depthTest = true;
      Image zbuffered;
      Renderer(z).Render(s, MakeView(s.cameras.front(), o.width, o.height), zbuffered);
      EXPECT_NE(zbuffered.pixels, scalar.pixels);
    }
  }
}

TEST_P(RendererSimd, SimdTilesGiveTheScalarReferenceBytes) {
  // The showcase (textured floor, every light kind) and a textured quad at a slant, in every
  // shading model, with cut-outs: the SSE2 and AVX2 tile stages and the scalar reference write
  // the same pixels.
  for (const char* name : {"showcase", "cornell"}) {
    Scene s = MakeBuiltinScene(name);
    Texture checker;
    checker.levels.resize(1);
    checker.levels[0].width = 64;  // minified in the distance, magnified near
    checker.levels[0].height = 32;
    for (uint32_t i = 0; i < 64 * 32; ++i)  // a quarter of the texels transparent
      checker.levels[0].texels.push_back((i % 4 == 1 ? 0x40000000u : 0xFF000000u) |
                                         (i * 0x0705F3u));
    checker.BuildMips();
    s.textures.push_back(checker);
    Texture clamped = checker;  // lightmaps clamp, as Quake III's do
    clamped.wrapU = clamped.wrapV = WrapMode::Clamp;
    s.textures.push_back(clamped);
    for (size_t i = 0; i < s.materials.size(); ++i) {
      s.materials[i].diffuseTexture = static_cast<int>(s.textures.size()) - 2;
      if (i % 2 == 1) s.materials[i].lightmap = static_cast<int>(s.textures.size()) - 1;
      s.materials[i].alphaTest = i % 3 == 0;            // cut-outs, lit and lightmapped
      if (i % 4 == 2) s.materials[i].diffuse.a = 0.5f;  // translucent vertices (alpha < 1)
    }
    for (Mesh& m : s.meshes) {
      m.uv1 = m.uv0;
      for (uv2& uv : m.uv1) uv = {uv.u * 1.7f - 0.3f, uv.v * 1.3f - 0.2f};  // beyond the edges
      for (uv2& uv : m.uv0) uv = {uv.u * 9.0f, uv.v * 7.0f};  // repeated: minified far away
    }
    auto compare = [&](Shading sh, bool textures) {
      RenderOptions o = Options(sh, 2);
      o.width = 301;
      o.height = 163;
      o.textures = textures;
      Image scalar;
      ExpectSimdGivesScalarBytes(
          GetParam(), s, MakeView(s.cameras.front(), o.width, o.height), o, true,
          std::string(name) + ", shading " + std::to_string(int(sh)) + ", ", scalar);
    };
    // Every shading model with textures, then flat and Gouraud without (Gouraud's specular
    // folded into the diffuse colour per vertex, most triangles then with none to interpolate).
    for (Shading sh :
         {Shading::Flat, Shading::Gouraud, Shading::Phong, Shading::Depth, Shading::Normals})
      compare(sh, true);
    compare(Shading::Flat, false);
    compare(Shading::Gouraud, false);
    // Lightmaps magnified tens of times, as a level's are: groups of pixels inside one texel
    // cell, and across cell edges and the clamped border.
    for (Mesh& m : s.meshes)
      for (uv2& uv : m.uv1) uv = {uv.u * 0.05f - 0.01f, uv.v * 0.04f + 0.005f};
    compare(Shading::Gouraud, true);
    compare(Shading::Flat, true);
    // A light of negative colour (Direct3D allows it): sums below 0 clamp to 0 in every path.
    Light dark;
    dark.type = LightType::Directional;
    dark.direction = point3(0.2f, -1.0f, 0.3f);
    dark.diffuse = color4(-3.0f, 0.5f, -0.2f, 1.0f);
    dark.specular = color4(-1.0f, -1.0f, 2.0f, 1.0f);
    s.lights.push_back(dark);
    compare(Shading::Gouraud, false);
    compare(Shading::Flat, true);
  }
}

TEST_P(RendererSimd, PlainTrianglesWithLitSpecularVerticesGiveTheScalarReferenceBytes) {
  // A finely divided quad filling the frame, its first rows plain and the rest textured. The
  // row of vertices they share is lit for the textured material (the last range naming a vertex
  // wins), which keeps its specular apart: the plain triangles beside it interpolate one. The
  // small triangles also reach every tile's last row and column.
  Material plain;
  plain.diffuse = color4(0.6f, 0.5f, 0.3f, 1);
  plain.specular = color4(0.9f, 0.8f, 1.0f, 1);
  plain.power = 12.0f;
  Material textured = plain;
  textured.diffuseTexture = 0;
  Scene s = QuadScene(26, 20, 6, plain);
  s.meshes[0] = Plane(26, 20, 64, 48, 0);
  s.materials.push_back(textured);
  Texture t;
  t.levels.resize(1);
  t.levels[0].width = t.levels[0].height = 8;
  for (uint32_t i = 0; i < 64; ++i) t.levels[0].texels.push_back(0xFF000000u | (i * 0x0B0503u));
  t.BuildMips();
  s.textures.push_back(t);
  Mesh& m = s.meshes[0];
  const auto half = static_cast<uint32_t>(m.indices.size() / 2 / 3 * 3);
  m.ranges = {{0, half, 0}, {half, static_cast<uint32_t>(m.indices.size()) - half, 1}};
  Light light;
  light.type = LightType::Point;
  light.position = point3(1.0f, 0.5f, 3.0f);
  s.lights.push_back(light);
  for (Shading sh : {Shading::Gouraud, Shading::Flat}) {
    RenderOptions o = Options(sh, 2);
    o.width = 301;
    o.height = 191;
    Image scalar;
    ExpectSimdGivesScalarBytes(GetParam(), s, MakeView(FrontCamera(), o.width, o.height), o, false,
                               "shading " + std::to_string(int(sh)) + ", ", scalar);
    size_t lit = 0;  // the specular shows
    for (const uint32_t p : scalar.pixels) lit += Channel(p, 2) > 200 ? 1 : 0;
    EXPECT_GT(lit, 100u);
  }
}

TEST_P(RendererSimd, PlainTrianglesDrawnWholeAndTexturedOnesTakePixelsFromEachOtherEitherWay) {
  // Five tilted quads crossing one another, drawn plain, textured, plain, cut-out, plain: each
  // lies nearer than the others in some pixels and farther in others. So pixels pass both ways
  // between the plain triangles the AVX2 raster pass draws whole and the triangles it leaves to
  // the shade pass, within tiles that hold both kinds, and every path must give the scalar
  // reference's bytes.
  Texture t;
  t.levels.resize(1);
  t.levels[0].width = t.levels[0].height = 8;
  for (uint32_t i = 0; i < 64; ++i)  // every third texel transparent: a cut-out's holes
    t.levels[0].texels.push_back((i % 3 == 0 ? 0x10000000u : 0xFF000000u) | (i * 0x0B0503u));
  t.BuildMips();
  Scene s;
  s.textures.push_back(t);
  Material plain, textured, cut;
  plain.diffuse = color4(0.2f, 0.7f, 0.4f, 1);
  plain.specular = color4(0.8f, 0.8f, 0.8f, 1);
  plain.power = 8.0f;
  textured = plain;
  textured.diffuseTexture = 0;
  cut = textured;
  cut.alphaTest = true;
  s.materials = {plain, textured, cut};
  const int kinds[5] = {0, 1, 0, 2, 0};
  for (int q = 0; q < 5; ++q) {
    s.meshes.push_back(Plane(5, 4, 7, 6, kinds[q]));
    const float turn = 0.35f * float(q - 2);
    s.instances.push_back(
        {q, matrix4::XRot(-kPi / 2.0f) * matrix4::YRot(turn) * matrix4::ZRot(0.2f * turn) *
                matrix4::Translation(point3(0.3f * float(q - 2), 0, 5))});
  }
  Light light;
  light.type = LightType::Point;
  light.position = point3(-1.0f, 1.0f, 1.0f);
  s.lights.push_back(light);
  s.ambient = color4(0.1f, 0.1f, 0.1f, 1);
  for (Shading sh : {Shading::Gouraud, Shading::Flat}) {
    RenderOptions o = Options(sh, 2);
    o.cull = CullMode::None;
    o.width = 203;
    o.height = 141;
    Image scalar;
    ExpectSimdGivesScalarBytes(GetParam(), s, MakeView(FrontCamera(), o.width, o.height), o, true,
                               "shading " + std::to_string(int(sh)) + ", ", scalar);
  }
}

TEST_P(RendererSimd, SimdRasterGivesEdgePixelsToTheSameTriangles) {
  // Small triangles with their vertices on pixel centres (edges through centres, where the
  // top-left rule decides) and at random sub-pixel spots, each vertex its own colour: every
  // SIMD raster path must give each pixel to the same triangle as the scalar reference.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jitter(-0.5f, 0.5f);
  Scene s;
  for (int variant = 0; variant < 2; ++variant) {
    Mesh m;
    const int cols = 40, rows = 30;
    for (int j = 0; j < rows; ++j)
      for (int i = 0; i < cols; ++i) {
        const int step = 3 + (i + j) % 3;  // 3 to 5 pixels apart
        float px = float(i * 4 + (j % 2)) - 0.5f * float(step % 2), py = float(j * 4);
        if (variant == 1) {
          px += jitter(rng);
          py += jitter(rng);
        }
        const point3 p = PixelOnPlane(0, 0, 4.0f);
        const point3 q = PixelOnPlane(1, 1, 4.0f);
        m.positions.push_back(point3(p.x + (q.x - p.x) * px, p.y + (q.y - p.y) * py, 4.0f));
        m.colors.push_back(color4(float(rng() % 256) / 255.0f, float(rng() % 256) / 255.0f,
                                  float(rng() % 256) / 255.0f, 1));
        m.normals.push_back(point3(0, 0, -1));
      }
    for (int j = 0; j + 1 < rows; ++j)
      for (int i = 0; i + 1 < cols; ++i) {
        const auto a = uint32_t(j * cols + i), b = a + 1, c = a + uint32_t(cols), d = c + 1;
        // Rotated corner orders and both windings, so that each edge slot of the setup meets
        // edges through pixel centres.
        const uint32_t t[2][3] = {{a, b, c}, {b, d, c}};
        for (int k = 0; k < 2; ++k) {
          const int r = (i + 2 * j + k) % 3;
          const bool flip = (i + j) % 4 == 0;
          const uint32_t p0 = t[k][r], p1 = t[k][(r + 1) % 3], p2 = t[k][(r + 2) % 3];
          m.indices.insert(m.indices.end(), {p0, flip ? p2 : p1, flip ? p1 : p2});
        }
      }
    s.meshes.push_back(m);
    s.instances.push_back({static_cast<int>(s.meshes.size()) - 1,
                           matrix4::Translation(point3(0, 0, float(variant)))});
  }
  Material plain;  // the vertex colours, lit head-on by a white light (no specular)
  plain.specular = color4(0, 0, 0, 1);
  s.materials.push_back(plain);
  s.lights.push_back(Light{});  // travelling +z, onto the normals -z
  s.ambient = color4(0, 0, 0, 1);
  RenderOptions o = Options(Shading::Gouraud);
  o.cull = CullMode::None;
  Image scalar;
  ExpectSimdGivesScalarBytes(GetParam(), s, MakeView(FrontCamera(), kW, kH), o, false, "", scalar);
  size_t distinct = 0;
  for (size_t i = 1; i < scalar.pixels.size(); ++i)
    distinct += scalar.pixels[i] != scalar.pixels[i - 1];
  EXPECT_GT(distinct, size_t(kW * kH / 4));  // small triangles everywhere
}

TEST(Renderer, BadGeometryIsSkippedNotDrawnOrCrashed) {
  Mesh m;
  m.positions = {point3(-1, -1, 4), point3(0, 1, 4), point3(1, -1, 4), point3(NAN, 0, 4),
                 point3(INFINITY, 1, 4)};
  m.indices = {0, 1, 2, 0, 3, 2, 4, 1, 2, 0, 1, 99};  // NaN, infinity, out of range
  Scene s;
  s.meshes.push_back(m);
  s.instances.push_back({0, matrix4::Identity});
  s.instances.push_back({5, matrix4::Identity});  // no such mesh
  RenderStats stats;
  Image img;
  Renderer(Options(Shading::Phong))
      .Render(s, MakeView(FrontCamera(), kW, kH), img, nullptr, &stats);
  EXPECT_EQ(stats.trianglesDrawn, 1u);
  EXPECT_EQ(stats.trianglesCulled, 3u);
}

}  // namespace
}  // namespace gimbal
