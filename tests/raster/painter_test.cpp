// The painter's algorithm through a BSP tree (bsp/painter.hpp) drawn with the depth test off,
// against the z-buffer: on closed meshes and Quake III levels, from several views, the painter's
// image is the z-buffered image of the same piece mesh but where surfaces tie, and the piece
// mesh covers every pixel the original scene covers (no cracks from splits or T-junctions).
#include "gimbal/bsp/painter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "gimbal/io/image.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/io/quake3.hpp"
#include "gimbal/raster/renderer.hpp"
#include "gimbal/scene/primitives.hpp"

namespace gimbal {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr int kW = 320, kH = 240;
const std::string kData = GIMBAL_DATA_DIR;
const std::string kBunny = kData + "/usr/share/glmark2/models/bunny.obj";
const std::string kMaps = kData + "/usr/share/games/openarena/baseoa/pak1-maps.pk3";

struct Counts {
  size_t covered = 0;       // pixels the z-buffered piece mesh covers
  size_t untied = 0;        // painter's != the z-buffer's in the same order, where no depths tie
  size_t painterDiff = 0;   // painter's colour != the z-buffered piece mesh's
  size_t painterHoles = 0;  // covered by the z-buffered pieces, background in the painter's
  size_t cracks = 0;        // covered by the original, not by the pieces
  size_t originalDiff = 0;  // pieces' colour != the original's
  size_t originalFar = 0;   // by more than kFar in a channel
  size_t silhouette = 0;    // covered by the original, not by the pieces, at its outline
};

// Retessellation moves colours by a few steps (lighting and texture coordinates interpolated
// from other vertices, rounded); more than this in a channel is a different surface.
constexpr int kFar = 24;

int ChannelDistance(uint32_t a, uint32_t b) {
  int d = 0;
  for (int c = 0; c < 3; ++c)
    d = std::max(d, std::abs(int((a >> (8 * c)) & 0xFFu) - int((b >> (8 * c)) & 0xFFu)));
  return d;
}

bool Covered(const ImageF& depth, size_t i) { return depth.data[i] < 1.0f; }

// Whether the tree's second surface along pixel (x, y)'s ray (from `eye`, through the far plane
// at t = 1; toWorld inverts view * projection) lies within a thousandth of the first's distance.
bool NearTie(const BspTree& tree, const matrix4& toWorld, const point3& eye, int x, int y) {
  const float nx = (float(x) + 0.5f) / float(kW) * 2.0f - 1.0f;
  const float ny = 1.0f - (float(y) + 0.5f) / float(kH) * 2.0f;
  const point4 f = point4(nx, ny, 1.0f, 1.0f) * toWorld;
  const point3 dir = point3(f.x / f.w, f.y / f.w, f.z / f.w) - eye;
  const std::optional<hit3> first = tree.Intersect(ray3(eye, dir));
  if (!first) return false;
  const std::optional<hit3> second = tree.Intersect(
      ray3(eye, dir, std::nextafter(first->t, std::numeric_limits<float>::infinity())));
  return second && second->t - first->t <= 1e-3f * first->t;
}

// Draws `source` from `camera` three ways: the original z-buffered, the piece mesh z-buffered,
// the piece mesh back to front without the depth test. GIMBAL_PAINTER_DIR=folder keeps the
// images there for a look.
Counts CompareViews(const Scene& source, const BspTree& tree, PainterMesh& pm, const Camera& camera,
                    Shading shading, const std::string& name) {
  RenderOptions o;
  o.width = kW;
  o.height = kH;
  o.shading = shading;
  o.threads = 2;
  const View view = MakeView(camera, kW, kH);
  Image original, pieces, painter;
  ImageF originalDepth, piecesDepth, painterDepth;
  Renderer z(o);
  const std::optional<matrix4> toWorld = matrix4::InverseGeneral(view.view * view.projection);
  EXPECT_TRUE(toWorld.has_value());
  if (!toWorld) return {};
  z.Render(source, view, original, &originalDepth);
  pm.Unordered();
  z.Render(pm.scene, view, pieces, &piecesDepth);
  // Ties: where the z-buffer's image changes when the pieces come in the opposite order (the
  // less-or-equal test lets the later of two equal depths win).
  std::vector<uint32_t> order;
  Image frontFirst, backFirst;
  pm.Order(tree, camera.eye, order, true);
  z.Render(pm.scene, view, frontFirst);
  pm.Order(tree, camera.eye, order);
  z.Render(pm.scene, view, backFirst);
  o.depthTest = false;
  Renderer(o).Render(pm.scene, view, painter, &painterDepth);
  Counts c;
  std::vector<size_t> untiedAt;
  for (size_t i = 0; i < pieces.pixels.size(); ++i) {
    const bool covered = Covered(piecesDepth, i);
    c.covered += covered;
    c.painterDiff += painter.pixels[i] != pieces.pixels[i];
    // Not an exact tie: then the surface behind the nearest along the pixel's ray must be
    // within a thousandth of its distance (a near tie, as decals are).
    if (painter.pixels[i] != backFirst.pixels[i] && frontFirst.pixels[i] == backFirst.pixels[i] &&
        !NearTie(tree, *toWorld, camera.eye, int(i % kW), int(i / kW)))
      untiedAt.push_back(i);
    c.painterHoles += covered && painterDepth.data[i] != 0.0f;
    if (Covered(originalDepth, i) && !covered) {
      // At the original's outline (a neighbour is background there), the outline moved by a
      // sample: split vertices on a silhouette edge are on it only to rounding. Else a crack.
      const int x = int(i % kW), y = int(i / kW);
      bool outline = false;
      for (const auto& [dx, dy] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
        const int nx = x + dx, ny = y + dy;
        if (nx >= 0 && nx < kW && ny >= 0 && ny < kH &&
            !Covered(originalDepth, size_t(ny) * kW + size_t(nx)))
          outline = true;
      }
      (outline ? c.silhouette : c.cracks) += 1;
    }
    c.originalFar += ChannelDistance(original.pixels[i], pieces.pixels[i]) > kFar;
    c.originalDiff += original.pixels[i] != pieces.pixels[i];
  }
  c.untied = untiedAt.size();
  if (const char* dir = std::getenv("GIMBAL_PAINTER_DIR")) {
    WritePng(std::string(dir) + "/" + name + "-original.png", original);
    WritePng(std::string(dir) + "/" + name + "-pieces.png", pieces);
    WritePng(std::string(dir) + "/" + name + "-painter.png", painter);
    // White: the painter's differs; red: the pieces' far from the original's; blue: a crack.
    Image diff = pieces;
    for (size_t i = 0; i < diff.pixels.size(); ++i) {
      uint32_t& d = diff.pixels[i];
      d = 0xFF000000u | ((d >> 2) & 0x3F3F3Fu);
      if (ChannelDistance(original.pixels[i], pieces.pixels[i]) > kFar) d = 0xFF0000FFu;
      if (Covered(originalDepth, i) && !Covered(piecesDepth, i)) d = 0xFFFF0000u;
      if (painter.pixels[i] != pieces.pixels[i]) d = 0xFFFFFFFFu;
    }
    for (const size_t i : untiedAt) diff.pixels[i] = 0xFF00FFFFu;  // yellow: not a tie
    WritePng(std::string(dir) + "/" + name + "-diff.png", diff);
  }
  std::printf(
      "%s: covered %zu, painter differs %zu, holes %zu; against the original: cracks "
      "%zu, outline moved %zu, differs %zu, by more than %d %zu; not ties %zu\n",
      name.c_str(), c.covered, c.painterDiff, c.painterHoles, c.cracks, c.silhouette,
      c.originalDiff, kFar, c.originalFar, c.untied);
  return c;
}

// Cameras around the scene's bounds, looking at its centre.
std::vector<Camera> OrbitCameras(const Scene& scene, int count, float distance) {
  const aabb3 b = scene.Bounds();
  const point3 centre = b.Center();
  const float r = b.Extent().Mag() * 0.5f * distance;
  std::vector<Camera> cams;
  for (int i = 0; i < count; ++i) {
    const float yaw = 2.0f * kPi * float(i) / float(count) + 0.3f;
    const float pitch = 0.5f * std::sin(float(i) * 1.7f);
    Camera c;
    c.eye = centre + point3(std::cos(yaw) * std::cos(pitch), std::sin(pitch),
                            std::sin(yaw) * std::cos(pitch)) *
                         r;
    c.target = centre;
    c.fovX = 50.0f * kPi / 180.0f;
    c.zNear = r * 0.05f;
    c.zFar = r * 4.0f;
    cams.push_back(c);
  }
  return cams;
}

// A closed mesh: the painter's image equals the z-buffered one (back faces culled, no ties), and
// the pieces cover what the original covers.
void ExpectClosedMeshMatches(const Scene& s, const std::string& name, bool closed) {
  const BspTree tree = BspTree::Build(s);
  ASSERT_EQ(tree.Stats().closed, closed) << name;
  ASSERT_GT(tree.Stats().splits, 0u) << name;  // pieces and T-junctions to get right
  PainterMesh pm = PainterMesh::Build(s, tree);
  int view = 0;
  for (const Camera& c : OrbitCameras(s, 4, 1.6f)) {
    const Counts n = CompareViews(s, tree, pm, c, Shading::Phong, name + std::to_string(view++));
    EXPECT_GT(n.covered, size_t(kW * kH / 20)) << name;
    EXPECT_EQ(n.painterDiff, 0u) << name << " view " << view;
    EXPECT_EQ(n.untied, 0u) << name << " view " << view;
    EXPECT_EQ(n.painterHoles, 0u) << name << " view " << view;
    EXPECT_EQ(n.cracks, 0u) << name << " view " << view;
    EXPECT_LE(n.originalFar, n.covered / 500) << name << " view " << view;
  }
}

Scene OneMesh(Mesh m) {
  Scene s;
  s.meshes.push_back(std::move(m));
  s.materials.push_back(Material{});
  s.materials[0].diffuse = color4(0.8f, 0.6f, 0.4f, 1.0f);
  s.materials[0].specular = color4(0.5f, 0.5f, 0.5f, 1.0f);
  s.materials[0].power = 20.0f;
  s.instances.push_back({0, matrix4::Identity});
  Light l;
  l.direction = point3(0.3f, -0.5f, 1.0f).Normalized();
  s.lights.push_back(l);
  return s;
}

TEST(Painter, ClosedPrimitivesMatchTheZBuffer) {
  // Two interlocked tori: the BSP tree cuts each by the other's planes.
  Scene s = OneMesh(Torus(1.0f, 0.35f, 24, 12, 0));
  Scene other = OneMesh(Torus(1.0f, 0.35f, 24, 12, 0));
  s.Append(std::move(other), matrix4::XRot(kPi / 2.0f) * matrix4::Translation(point3(1, 0, 0)));
  ExpectClosedMeshMatches(s, "tori", true);
  ExpectClosedMeshMatches(OneMesh(Sphere(1.0f, 24, 12, 0)), "sphere", true);
  ExpectClosedMeshMatches(OneMesh(Teapot(1.0f, 6, 0)), "teapot", false);
}

TEST(Painter, BunnyMatchesTheZBuffer) {
  if (!std::filesystem::exists(kBunny)) GTEST_SKIP() << "run scripts/fetch-data";
  Scene s = LoadScene(kBunny);
  Light l;
  l.direction = point3(0.3f, -0.5f, 1.0f).Normalized();
  s.lights = {l};
  const BspTree tree = BspTree::Build(s);
  PainterMesh pm = PainterMesh::Build(s, tree);
  std::printf("bunny: %zu triangles, %zu pieces, tree %.1f ms, pieces %.1f ms\n", s.TriangleCount(),
              tree.Polygons().size(), tree.Stats().buildMs, pm.buildMs);
  int view = 0;
  for (const Camera& c : OrbitCameras(s, 4, 1.4f)) {
    const Counts n = CompareViews(s, tree, pm, c, Shading::Phong, "bunny" + std::to_string(view++));
    EXPECT_GT(n.covered, size_t(kW * kH / 20));
    EXPECT_EQ(n.painterDiff, 0u);
    EXPECT_EQ(n.painterHoles, 0u);
    EXPECT_EQ(n.cracks, 0u);
    EXPECT_LE(n.originalFar, n.covered / 500);
  }
}

void ExpectLevelMatches(const std::string& map) {
  if (!std::filesystem::exists(kMaps)) GTEST_SKIP() << "run scripts/fetch-data";
  SceneLoadOptions load;
  load.quake3.loadTextures = false;
  const Scene s = LoadScene(kMaps + ":maps/" + map + ".bsp", load);
  ASSERT_GE(s.cameras.size(), 2u) << map << ": no spawn points";
  const BspTree tree = BspTree::Build(s);
  PainterMesh pm = PainterMesh::Build(s, tree);
  std::printf("%s: %zu triangles, %zu pieces, %zu junction vertices, %zu centre fans, %.1f ms\n",
              map.c_str(), s.TriangleCount(), tree.Polygons().size(), pm.junctionVertices,
              pm.centreFans, pm.buildMs);
  std::vector<Camera> cams;
  for (size_t i = 0; i < s.cameras.size() && cams.size() < 3; i += 1 + s.cameras.size() / 3)
    cams.push_back(s.cameras[i]);
  int view = 0;
  for (const Camera& c : cams) {
    const Counts n = CompareViews(s, tree, pm, c, Shading::Gouraud, map + std::to_string(view++));
    EXPECT_GT(n.covered, size_t(kW * kH / 2)) << map;
    // Decals and overlapping faces tie: exactly (the z-buffer's image changes with the order)
    // or nearly (the ray's second surface is as near); the rest, on flat floors that take
    // overlays, are ties the ray test misses (equal distances it steps over).
    EXPECT_LE(n.painterDiff, n.covered / 500) << map << " view " << view;
    EXPECT_LE(n.untied, n.covered / 800) << map << " view " << view;
    EXPECT_EQ(n.painterHoles, 0u) << map << " view " << view;
    EXPECT_EQ(n.cracks, 0u) << map << " view " << view;
    EXPECT_LE(n.originalFar, n.covered / 500) << map << " view " << view;
  }
}

TEST(Painter, QuakeLevelInyardMatchesTheZBuffer) { ExpectLevelMatches("ctf_inyard"); }
TEST(Painter, QuakeLevelDm1MatchesTheZBuffer) { ExpectLevelMatches("oa_dm1"); }

}  // namespace
}  // namespace gimbal
