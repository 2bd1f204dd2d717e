// The tracer against independent answers: the rasterizer's depth buffer and Phong image of the
// same view, and hand-computed pixels (in double) of tiny scenes for shadows, mirrors and glass;
// then its own invariants: any thread count and any crop give the same bytes, and degenerate
// scenes give no NaN.
#include "gimbal/rt/tracer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <vector>

#include "gimbal/io/load_scene.hpp"
#include "gimbal/raster/renderer.hpp"
#include "gimbal/scene/builtin.hpp"
#include "gimbal/scene/primitives.hpp"

namespace gimbal {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

double Psnr(const Image& a, const Image& b) {
  double se = 0.0;
  for (size_t i = 0; i < a.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const double d =
          double((a.pixels[i] >> (8 * c)) & 0xFF) - double((b.pixels[i] >> (8 * c)) & 0xFF);
      se += d * d;
    }
  const double mse = se / (3.0 * double(a.pixels.size()));
  return mse == 0.0 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / mse);
}

struct Traced {
  TraceImages images;
  TraceStats stats;
};

Traced TraceScene(const Scene& scene, const View& view, const TraceOptions& options,
                  std::span<const Light> lights, const color4& ambient) {
  const std::unique_ptr<Accel> accel = BuildAccel(scene, AccelKind::Auto);
  Tracer tracer(options);
  Traced t;
  t.stats = tracer.Render(scene, *accel, view, lights, ambient, t.images);
  return t;
}

Traced TraceScene(const Scene& scene, const View& view, const TraceOptions& options) {
  return TraceScene(scene, view, options, scene.lights, scene.ambient);
}

Image Rasterize(const Scene& scene, const View& view, int w, int h, ImageF* depth,
                const color4& background = color4::Black) {
  RenderOptions ro;
  ro.width = w;
  ro.height = h;
  ro.shading = Shading::Phong;
  ro.background = background;
  ro.threads = 2;
  Renderer renderer(ro);
  Image image;
  renderer.Render(scene, view, image, depth);
  return image;
}

// The bunny, if the test data is there, framed by FramingCamera.
bool LoadBunny(Scene& s) {
  const std::string path = std::string(GIMBAL_DATA_DIR) + "/usr/share/glmark2/models/bunny.obj";
  if (!std::filesystem::exists(path)) return false;
  s = LoadScene(path);
  return true;
}

View FramedView(const Scene& s, int w, int h) {
  if (!s.cameras.empty()) return MakeView(s.cameras.front(), w, h);
  return MakeView(FramingCamera(s, DegToRad(60.0f), w, h), w, h);
}

std::vector<Light> LightsOf(const Scene& s, const View& view) {
  if (!s.lights.empty()) return s.lights;
  Light l;  // as gimbal render: a white light from the camera
  const matrix4 toWorld = matrix4::Inverse(view.view);
  l.direction = TransformVector(point3(0, 0, 1), toWorld).Normalized();
  return {l};
}

// Traced depth (distance from the eye) against the z-buffer taken back to distance: the
// projection's depth inverted to view-space z, times the length of the camera ray that reaches
// the plane z = 1.
void ExpectDepthMatches(const Scene& scene, int w, int h) {
  const View view = FramedView(scene, w, h);
  ImageF zbuf;
  Rasterize(scene, view, w, h, &zbuf);
  TraceOptions o;
  o.width = w;
  o.height = h;
  o.aovs = kAovDepth;
  o.threads = 2;
  const Traced t = TraceScene(scene, view, o);
  const matrix4& p = view.projection;
  int both = 0, close = 0, maskDiffers = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float z = zbuf.At(x, y), d = t.images.depth.At(x, y);
      const bool rasterHit = z<1.0f, traceHit = d> 0.0f;
      if (rasterHit != traceHit) {
        ++maskDiffers;
        continue;
      }
      if (!rasterHit) continue;
      ++both;
      const double viewZ = double(p._43) / (double(z) - double(p._33));
      const ray3 r = CameraRay(view, w, h, float(x) + 0.5f, float(y) + 0.5f);
      const double want = viewZ * double(r.dir.Mag());
      if (std::fabs(want - d) <= 2e-3 * want) ++close;
    }
  }
  EXPECT_GT(both, w * h / 10);
  EXPECT_LE(maskDiffers, w * h / 100) << "hit and miss differ on more than 1% of the pixels";
  EXPECT_GE(close, both - both / 100) << "depth differs by more than 0.2% on over 1% of hits";
}

TEST(Tracer, DepthMatchesTheRasterizersZBuffer) {
  ExpectDepthMatches(MakeBuiltinScene("showcase"), 160, 90);
  Scene bunny;
  if (LoadBunny(bunny)) ExpectDepthMatches(bunny, 120, 90);
}

// Without shadows and bounces, every pixel is the rasterizer's Phong model at the same sample.
void ExpectPhongMatches(const Scene& scene, int w, int h, double minPsnr) {
  const View view = FramedView(scene, w, h);
  const std::vector<Light> lights = LightsOf(scene, view);
  const color4 background(0.1f, 0.2f, 0.3f, 1.0f);
  RenderOptions ro;
  ro.width = w;
  ro.height = h;
  ro.shading = Shading::Phong;
  ro.background = background;
  ro.threads = 2;
  Renderer renderer(ro);
  Image raster;
  renderer.Render(scene, view, lights, scene.ambient, raster);
  TraceOptions o;
  o.width = w;
  o.height = h;
  o.shadows = false;
  o.maxDepth = 0;
  o.background = background;
  o.threads = 2;
  const Traced t = TraceScene(scene, view, o, lights, scene.ambient);
  const double psnr = Psnr(raster, t.images.color);
  EXPECT_GE(psnr, minPsnr);
  int same = 0;
  for (size_t i = 0; i < raster.pixels.size(); ++i)
    same += raster.pixels[i] == t.images.color.pixels[i];
  std::printf("  %dx%d: PSNR %.2f dB, %.1f%% of the pixels the same bytes\n", w, h, psnr,
              100.0 * same / double(raster.pixels.size()));
}

TEST(Tracer, WithoutShadowsOrBouncesMatchesPhongRasterization) {
  ExpectPhongMatches(MakeBuiltinScene("showcase"), 160, 90, 35.0);
  ExpectPhongMatches(MakeBuiltinScene("cornell"), 96, 96, 35.0);
  Scene bunny;
  if (LoadBunny(bunny)) ExpectPhongMatches(bunny, 120, 90, 35.0);
}

TEST(Tracer, TexturedLightmappedLevelMatchesRasterization) {
  const std::string pk3 =
      std::string(GIMBAL_DATA_DIR) + "/usr/share/games/openarena/baseoa/pak1-maps.pk3";
  if (!std::filesystem::exists(pk3)) GTEST_SKIP() << "no test data";
  const Scene level = LoadScene(pk3 + ":maps/ctf_inyard.bsp");
  ExpectPhongMatches(level, 128, 72, 30.0);
}

// A material that only glows: its pixels are `emissive` whatever the light.
int Glow(Scene& s, const color4& emissive) {
  Material m;
  m.diffuse = m.ambient = m.specular = color4(0, 0, 0, 1);
  m.emissive = emissive;
  s.materials.push_back(m);
  return int(s.materials.size()) - 1;
}

void Add(Scene& s, Mesh mesh, const matrix4& world) {
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back({int(s.meshes.size()) - 1, world});
}

uint32_t Pack(double r, double g, double b, double a = 1.0) {
  return Image::PackRgba8(color4(float(r), float(g), float(b), float(a)));
}

// Bytes within one of each other per channel (float against double rounding).
bool Near(uint32_t a, uint32_t b) {
  for (int c = 0; c < 4; ++c) {
    const int d = int((a >> (8 * c)) & 0xFF) - int((b >> (8 * c)) & 0xFF);
    if (d < -1 || d > 1) return false;
  }
  return true;
}

// A floor lit straight down by a directional light, a box above it: the floor is
// ka * A + kd * L where the light reaches it and ka * A in the box's shadow, which is the box's
// footprint.
TEST(Tracer, ShadowsMatchHandComputedPixels) {
  Scene s;
  Material floor;
  floor.diffuse = {0.6f, 0.5f, 0.4f, 1.0f};
  floor.ambient = {0.5f, 0.5f, 0.5f, 1.0f};
  s.materials.push_back(floor);
  s.materials.push_back(floor);
  Add(s, Plane(8.0f, 8.0f, 1, 1, 0), matrix4());
  const double bx = 0.75, bz = 0.5;  // the box's half extents in x and z, 1 above the floor
  Add(s, Box(point3(float(bx), 0.25f, float(bz)), 1), matrix4::Translation({0.0f, 1.5f, 0.0f}));
  s.ambient = {0.2f, 0.2f, 0.2f, 1.0f};
  Light sun;
  sun.direction = {0.0f, -1.0f, 0.0f};
  sun.diffuse = {0.9f, 0.8f, 0.7f, 1.0f};
  s.lights.push_back(sun);
  Camera cam;
  cam.eye = {0.3f, 4.0f, -3.0f};
  cam.target = {0.0f, 0.0f, 0.2f};
  cam.fovX = DegToRad(70.0f);
  const int w = 64, h = 48;
  const View view = MakeView(cam, w, h);
  TraceOptions o;
  o.width = w;
  o.height = h;
  o.background = {0.0f, 0.0f, 1.0f, 1.0f};
  const Traced t = TraceScene(s, view, o);
  const uint32_t lit = Pack(0.5 * 0.2 + 0.6 * 0.9, 0.5 * 0.2 + 0.5 * 0.8, 0.5 * 0.2 + 0.4 * 0.7);
  const uint32_t dark = Pack(0.1, 0.1, 0.1);
  int checked = 0, shadowed = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const ray3 r = CameraRay(view, w, h, float(x) + 0.5f, float(y) + 0.5f);
      const double ox = r.origin.x, oy = r.origin.y, oz = r.origin.z;
      const double dx = r.dir.x, dy = r.dir.y, dz = r.dir.z;
      // Does the ray meet the box (slabs) first? Then skip: its colour is not the point here.
      double t0 = 0.0, t1 = 1e30;
      const double lo[3] = {-bx, 1.25, -bz}, hi[3] = {bx, 1.75, bz};
      const double o3[3] = {ox, oy, oz}, d3[3] = {dx, dy, dz};
      for (int k = 0; k < 3; ++k) {
        const double a = (lo[k] - o3[k]) / d3[k], b = (hi[k] - o3[k]) / d3[k];
        t0 = std::max(t0, std::min(a, b));
        t1 = std::min(t1, std::max(a, b));
      }
      if (t0 <= t1 + 1e-3) continue;  // the box, or a ray grazing it
      if (dy >= 0.0) continue;
      const double tf = -oy / dy, px = ox + tf * dx, pz = oz + tf * dz;
      if (std::fabs(px) > 3.9 || std::fabs(pz) > 3.9) continue;  // near the floor's edge
      // Within 2% of the shadow's edge either way is left out.
      const double ex = std::fabs(std::fabs(px) - bx), ez = std::fabs(std::fabs(pz) - bz);
      if (ex < 0.02 || ez < 0.02) continue;
      const bool inShadow = std::fabs(px) < bx && std::fabs(pz) < bz;
      shadowed += inShadow;
      ++checked;
      const uint32_t got = t.images.color.At(x, y);
      EXPECT_TRUE(Near(got, inShadow ? dark : lit))
          << "pixel " << x << "," << y << " got " << std::hex << got;
    }
  }
  EXPECT_GT(checked, w * h / 3);
  EXPECT_GT(shadowed, 30);
  EXPECT_GT(t.stats.rays.shadow, 0u);
  // Without shadow rays, the same floor is lit everywhere.
  o.shadows = false;
  const Traced u = TraceScene(s, view, o);
  EXPECT_EQ(u.stats.rays.shadow, 0u);
}

// A mirror (reflectivity 0.75, black itself) ahead of the camera and a small glowing square
// behind it: the mirror shows 0.75 of the square where the reflected ray meets it, and 0.75 of
// the background elsewhere.
TEST(Tracer, MirrorMatchesHandComputedPixels) {
  Scene s;
  Material mirror;
  mirror.diffuse = mirror.ambient = {0, 0, 0, 1};
  mirror.mirror = true;
  mirror.reflectivity = 0.75f;
  s.materials.push_back(mirror);
  const color4 e(0.8f, 0.6f, 0.2f, 1.0f);
  Glow(s, e);
  // The mirror: the plane z = 5 (Plane is y = 0 facing +y; XRot(-90) turns +y to -z).
  Add(s, Plane(20.0f, 20.0f, 1, 1, 0),
      matrix4::XRot(DegToRad(-90.0f)) * matrix4::Translation({0, 0, 5}));
  // The square behind the camera, at z = -5, x in [-1, 2], y in [-1, 1].
  Add(s, Plane(3.0f, 2.0f, 1, 1, 1),
      matrix4::XRot(DegToRad(-90.0f)) * matrix4::Translation({0.5f, 0, -5}));
  s.ambient = {0, 0, 0, 1};
  Camera cam;
  cam.eye = {0, 0, 0};
  cam.target = {0, 0, 1};
  cam.fovX = DegToRad(60.0f);
  const int w = 48, h = 32;
  const View view = MakeView(cam, w, h);
  const color4 bg(0.2f, 0.4f, 0.6f, 1.0f);
  TraceOptions o;
  o.width = w;
  o.height = h;
  o.background = bg;
  o.maxDepth = 1;
  const Traced t = TraceScene(s, view, o, {}, s.ambient);
  int onSquare = 0, checked = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const ray3 r = CameraRay(view, w, h, float(x) + 0.5f, float(y) + 0.5f);
      const double dx = r.dir.x, dy = r.dir.y, dz = r.dir.z;
      const double tm = 5.0 / dz;  // the mirror
      const double mx = dx * tm, my = dy * tm;
      // Reflected: (dx, dy, -dz) from (mx, my, 5) to z = -5.
      const double ts = 10.0 / dz, sx = mx + dx * ts, sy = my + dy * ts;
      if (std::fabs(sx - (-1.0)) < 0.02 || std::fabs(sx - 2.0) < 0.02 ||
          std::fabs(std::fabs(sy) - 1.0) < 0.02)
        continue;
      const bool square = sx > -1.0 && sx < 2.0 && std::fabs(sy) < 1.0;
      onSquare += square;
      ++checked;
      const uint32_t want = square ? Pack(0.75 * e.r, 0.75 * e.g, 0.75 * e.b)
                                   : Pack(0.75 * bg.r, 0.75 * bg.g, 0.75 * bg.b);
      EXPECT_TRUE(Near(t.images.color.At(x, y), want)) << "pixel " << x << "," << y;
    }
  }
  EXPECT_GT(onSquare, 20);
  EXPECT_GT(checked, w * h / 2);
  EXPECT_EQ(t.stats.rays.reflection, size_t(w * h));
  // No bounce left: the mirror's own colour (black).
  o.maxDepth = 0;
  const Traced u = TraceScene(s, view, o, {}, s.ambient);
  EXPECT_EQ(u.images.color.At(w / 2, h / 2), Pack(0, 0, 0));
}

// A glass slab (ior 1.5, z in [-0.5, 0.5]) between the camera and a glowing wall, seen head on
// through the image's centre pixel: each face reflects F = ((1.5 - 1) / 2.5)^2 = 0.04 and passes
// the rest, the light bouncing between the faces to the depth limit. The recursion by hand:
//   G(k): outside, at the front face = F Bg + (1 - F) H(k + 1)
//   H(k): inside, at the back face   = F J(k + 1) + (1 - F) E
//   J(k): inside, at the front face  = F H(k + 1) + (1 - F) Bg
// each 0 (the glass's own colour) at k = maxDepth.
double SlabG(int k, int maxDepth, double e, double bg);
double SlabH(int k, int maxDepth, double e, double bg) {
  if (k >= maxDepth) return 0.0;
  const double f = 0.04;
  const double j = k + 1 >= maxDepth ? 0.0 : f * SlabH(k + 2, maxDepth, e, bg) + (1 - f) * bg;
  return f * j + (1 - f) * e;
}
double SlabG(int k, int maxDepth, double e, double bg) {
  if (k >= maxDepth) return 0.0;
  return 0.04 * bg + 0.96 * SlabH(k + 1, maxDepth, e, bg);
}

Scene GlassScene(float slabBack, const color4& wall, const color4& glassGlow) {
  Scene s;
  Material glass;
  glass.diffuse = glass.ambient = {0, 0, 0, 1};
  glass.emissive = glassGlow;
  glass.transparent = true;
  glass.ior = 1.5f;
  s.materials.push_back(glass);
  Glow(s, wall);
  const float half = 0.5f * (0.5f - slabBack);
  Add(s, Box(point3(4.0f, 4.0f, half), 0), matrix4::Translation({0, 0, 0.5f - half}));
  Add(s, Plane(40.0f, 40.0f, 1, 1, 1),
      matrix4::XRot(DegToRad(-90.0f)) * matrix4::Translation({0, 0, 3}));
  s.ambient = {0, 0, 0, 1};
  return s;
}

TEST(Tracer, GlassSlabMatchesHandComputedPixels) {
  const color4 wall(0.9f, 0.5f, 0.25f, 1.0f), bg(0.3f, 0.6f, 0.1f, 1.0f);
  const Scene s = GlassScene(-0.5f, wall, color4(0, 0, 0, 1));
  Camera cam;
  cam.eye = {0, 0, -5};
  cam.target = {0, 0, 0};
  cam.fovX = DegToRad(40.0f);
  const int w = 33, h = 33;  // odd: the centre pixel's ray is the axis
  const View view = MakeView(cam, w, h);
  for (int depth = 1; depth <= 6; ++depth) {
    TraceOptions o;
    o.width = w;
    o.height = h;
    o.background = bg;
    o.maxDepth = depth;
    const Traced t = TraceScene(s, view, o, {}, s.ambient);
    const uint32_t want = Pack(SlabG(0, depth, wall.r, bg.r), SlabG(0, depth, wall.g, bg.g),
                               SlabG(0, depth, wall.b, bg.b));
    EXPECT_TRUE(Near(t.images.color.At(w / 2, h / 2), want))
        << "depth " << depth << ": got " << std::hex << t.images.color.At(w / 2, h / 2) << " want "
        << want;
  }
}

// From inside a thick slab, looking out through its face z = 0.5: head on, 4% reflects and 96%
// leaves toward the wall; at 60 degrees from the normal (past the critical angle of 41.8
// degrees) all of it reflects: with one bounce, the glass's own glow.
TEST(Tracer, TotalInternalReflection) {
  const color4 wall(0.9f, 0.5f, 0.25f, 1.0f), glow(0.1f, 0.2f, 0.7f, 1.0f);
  const Scene s = GlassScene(-20.0f, wall, glow);
  const int w = 33, h = 33;
  TraceOptions o;
  o.width = w;
  o.height = h;
  o.maxDepth = 1;
  Camera cam;
  cam.eye = {0, 0, 0};
  cam.fovX = DegToRad(20.0f);
  cam.target = {0, 0, 1};
  const Traced ahead = TraceScene(s, MakeView(cam, w, h), o, {}, s.ambient);
  EXPECT_TRUE(Near(ahead.images.color.At(w / 2, h / 2),
                   Pack(0.04 * glow.r + 0.96 * wall.r, 0.04 * glow.g + 0.96 * wall.g,
                        0.04 * glow.b + 0.96 * wall.b)));
  cam.target = {std::sin(DegToRad(60.0f)), 0, std::cos(DegToRad(60.0f))};
  const Traced slant = TraceScene(s, MakeView(cam, w, h), o, {}, s.ambient);
  EXPECT_TRUE(Near(slant.images.color.At(w / 2, h / 2), Pack(glow.r, glow.g, glow.b)))
      << std::hex << slant.images.color.At(w / 2, h / 2);
  EXPECT_EQ(slant.stats.rays.refraction, 0u);  // nothing leaves
}

// A cut-out quad at y = 1 over a floor, its texture transparent for x < 0 and opaque for x > 0,
// a light slanting down toward -x, the camera looking straight down: through the transparent half
// the floor shows, lit where the light came through that half and dark in the opaque half's
// shadow; the opaque half shows its own glow.
TEST(Tracer, CutOutsPassCameraAndShadowRays) {
  Scene s;
  Texture tex;
  tex.levels.push_back({2, 1, {0x00FFFFFFu, 0xFFFFFFFFu}});
  tex.wrapU = tex.wrapV = WrapMode::Clamp;
  s.textures.push_back(tex);
  Material floor;
  floor.diffuse = {0.6f, 0.5f, 0.4f, 1.0f};
  floor.ambient = {0.5f, 0.5f, 0.5f, 1.0f};
  s.materials.push_back(floor);
  Material leaf;
  leaf.diffuse = leaf.ambient = {0, 0, 0, 1};
  leaf.emissive = {0.5f, 0.4f, 0.3f, 1.0f};
  leaf.diffuseTexture = 0;
  leaf.alphaTest = true;
  s.materials.push_back(leaf);
  Add(s, Plane(10.0f, 10.0f, 1, 1, 0), matrix4());
  Add(s, Plane(2.0f, 2.0f, 1, 1, 1), matrix4::Translation({0, 1, 0}));
  s.ambient = {0.2f, 0.2f, 0.2f, 1.0f};
  Light sun;
  sun.direction = point3(-1.0f, -1.0f, 0.0f).Normalized();
  sun.diffuse = {0.9f, 0.8f, 0.7f, 1.0f};
  s.lights.push_back(sun);
  Camera cam;
  cam.eye = {-0.5f, 5.0f, 0.0f};
  cam.target = {-0.5f, 0.0f, 0.0f};
  cam.up = {0, 0, 1};
  cam.fovX = DegToRad(80.0f);
  const int w = 64, h = 64;
  const View view = MakeView(cam, w, h);
  TraceOptions o;
  o.width = w;
  o.height = h;
  const Traced t = TraceScene(s, view, o);
  const double c = std::sqrt(0.5);
  const uint32_t lit = Pack(0.1 + 0.6 * 0.9 * c, 0.1 + 0.5 * 0.8 * c, 0.1 + 0.4 * 0.7 * c);
  const uint32_t dark = Pack(0.1, 0.1, 0.1), glow = Pack(0.5, 0.4, 0.3);
  int counts[3] = {0, 0, 0};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const ray3 r = CameraRay(view, w, h, float(x) + 0.5f, float(y) + 0.5f);
      const double ox = r.origin.x, oy = r.origin.y, oz = r.origin.z;
      const double dx = r.dir.x, dy = r.dir.y, dz = r.dir.z;
      const double tq = (1.0 - oy) / dy, qx = ox + tq * dx, qz = oz + tq * dz;
      const bool onQuad = std::fabs(qx) < 1.0 && std::fabs(qz) < 1.0;
      if (std::fabs(qx) < 0.05 || std::fabs(std::fabs(qx) - 1.0) < 0.02 ||
          std::fabs(std::fabs(qz) - 1.0) < 0.02)
        continue;  // the cut's edge, the quad's rim
      uint32_t want;
      if (onQuad && qx > 0.0) {
        // The texel's alpha, filtered between the two texels (u = (x + 1) / 2).
        const double alpha = std::clamp(2.0 * (qx + 1.0) / 2.0 - 0.5, 0.0, 1.0);
        want = (glow & 0x00FFFFFFu) | (Pack(0, 0, 0, alpha) & 0xFF000000u);
        ++counts[0];
      } else {
        const double tf = -oy / dy, fx = ox + tf * dx, fz = oz + tf * dz;
        // Toward the light (+x, +y) up to the quad's plane.
        const double lx = fx + 1.0;
        if (std::fabs(lx) < 0.05 || std::fabs(std::fabs(lx) - 1.0) < 0.02 ||
            std::fabs(std::fabs(fz) - 1.0) < 0.02)
          continue;
        const bool shadow = lx > 0.0 && lx < 1.0 && std::fabs(fz) < 1.0;
        want = shadow ? dark : lit;
        ++counts[shadow ? 1 : 2];
      }
      EXPECT_TRUE(Near(t.images.color.At(x, y), want))
          << "pixel " << x << "," << y << " got " << std::hex << t.images.color.At(x, y) << " want "
          << want;
    }
  }
  EXPECT_GT(counts[0], 50);
  EXPECT_GT(counts[1], 50);
  EXPECT_GT(counts[2], 50);
  EXPECT_GT(t.stats.rays.passThrough, 0u);
}

// Two glowing halves meeting at x = 0, which runs through the middle of the centre column's
// pixels (an odd width): with 16 stratified samples (4 x 4), the box filter puts exactly two
// columns of strata on each side, and so does the tent (its inverse distribution maps the
// middle of the strata to the centre), so those pixels are the mean of the halves; one pixel to
// the right, the box sees only the right half, and so does the tent, whose support ends at the
// edge.
TEST(Tracer, StratifiedSamplesAverageAcrossAnEdge) {
  Scene s;
  const color4 a(0.9f, 0.1f, 0.3f, 1.0f), b(0.1f, 0.7f, 0.5f, 1.0f);
  Glow(s, a);
  Glow(s, b);
  const matrix4 facing = matrix4::XRot(DegToRad(-90.0f));
  Add(s, Plane(10.0f, 10.0f, 1, 1, 0), facing * matrix4::Translation({-5, 0, 5}));
  Add(s, Plane(10.0f, 10.0f, 1, 1, 1), facing * matrix4::Translation({5, 0, 5}));
  s.ambient = {0, 0, 0, 1};
  Camera cam;
  cam.eye = {0, 0, 0};
  cam.target = {0, 0, 1};
  const int w = 15, h = 9;
  const View view = MakeView(cam, w, h);
  for (const PixelFilter filter : {PixelFilter::Box, PixelFilter::Tent}) {
    TraceOptions o;
    o.width = w;
    o.height = h;
    o.samples = 16;
    o.filter = filter;
    const Traced t = TraceScene(s, view, o, {}, s.ambient);
    const uint32_t mean = Pack(0.5 * (a.r + b.r), 0.5 * (a.g + b.g), 0.5 * (a.b + b.b));
    for (int y = 0; y < h; ++y) {
      EXPECT_TRUE(Near(t.images.color.At(w / 2, y), mean))
          << "row " << y << " got " << std::hex << t.images.color.At(w / 2, y);
      // (Sixteen equal samples summed and scaled may round a last bit away.)
      EXPECT_TRUE(Near(t.images.color.At(w / 2 + 1, y), Pack(b.r, b.g, b.b))) << "row " << y;
      EXPECT_TRUE(Near(t.images.color.At(w / 2 - 1, y), Pack(a.r, a.g, a.b))) << "row " << y;
    }
    EXPECT_EQ(t.stats.rays.primary, size_t(16 * w * h));
  }
}

// Every output of a frame with everything on, for the invariance tests.
TraceOptions Everything(int w, int h) {
  TraceOptions o;
  o.width = w;
  o.height = h;
  o.aovs = kAovColor | kAovDepth | kAovNormal | kAovTriangle | kAovAo;
  o.samples = 4;
  o.filter = PixelFilter::Tent;
  o.aoSamples = 4;
  o.aoRadius = 2.0f;
  o.tileSize = 8;
  return o;
}

Scene ShinyShowcase() {
  Scene s = MakeBuiltinScene("showcase");
  s.materials[0].reflectivity = 0.3f;  // the floor
  s.materials[1].transparent = true;   // the red sphere
  return s;
}

void ExpectSameImages(const TraceImages& a, const TraceImages& b) {
  EXPECT_EQ(a.color.pixels, b.color.pixels);
  EXPECT_EQ(a.depth.data, b.depth.data);
  EXPECT_EQ(a.normal.data, b.normal.data);
  EXPECT_EQ(a.triangle.data, b.triangle.data);
  EXPECT_EQ(a.ao.data, b.ao.data);
}

TEST(Tracer, SameBytesForAnyThreadCount) {
  const Scene s = ShinyShowcase();
  const int w = 40, h = 24;
  const View view = FramedView(s, w, h);
  TraceOptions o = Everything(w, h);
  o.threads = 1;
  const Traced one = TraceScene(s, view, o);
  EXPECT_TRUE(one.stats.Complete());
  EXPECT_GT(one.stats.rays.refraction, 0u);
  EXPECT_GT(one.stats.rays.reflection, 0u);
  for (int threads : {2, 3}) {
    o.threads = threads;
    o.tileSize = 5 + threads;  // the tiling does not matter either
    const Traced t = TraceScene(s, view, o);
    ExpectSameImages(one.images, t.images);
    EXPECT_EQ(one.stats.rays.Total(), t.stats.rays.Total());
  }
}

TEST(Tracer, CropIsTheSameRectangleOfTheFullFrame) {
  const Scene s = ShinyShowcase();
  const int w = 40, h = 24;
  const View view = FramedView(s, w, h);
  TraceOptions o = Everything(w, h);
  o.threads = 2;
  const Traced full = TraceScene(s, view, o);
  const PixelRect rect{7, 5, 31, 18};
  o.crop = rect;
  const Traced crop = TraceScene(s, view, o);
  ASSERT_EQ(crop.images.color.width, rect.Width());
  ASSERT_EQ(crop.images.color.height, rect.Height());
  for (int y = rect.y0; y < rect.y1; ++y) {
    for (int x = rect.x0; x < rect.x1; ++x) {
      const int cx = x - rect.x0, cy = y - rect.y0;
      ASSERT_EQ(full.images.color.At(x, y), crop.images.color.At(cx, cy)) << x << "," << y;
      ASSERT_EQ(full.images.depth.At(x, y), crop.images.depth.At(cx, cy));
      ASSERT_EQ(full.images.triangle.At(x, y), crop.images.triangle.At(cx, cy));
      ASSERT_EQ(full.images.ao.At(x, y), crop.images.ao.At(cx, cy));
      for (int k = 0; k < 3; ++k)
        ASSERT_EQ(full.images.normal.At(x, y, k), crop.images.normal.At(cx, cy, k));
    }
  }
}

TEST(Tracer, AovsDescribeTheFirstHit) {
  // One quad facing the camera at distance 4: depth 4 / cos, normal toward the eye, triangles 0
  // and 1, and nothing to occlude it.
  Scene s;
  s.materials.push_back(Material{});
  Add(s, Plane(2.0f, 2.0f, 1, 1, 0),
      matrix4::XRot(DegToRad(-90.0f)) * matrix4::Translation({0, 0, 4}));
  Camera cam;
  cam.eye = {0, 0, 0};
  cam.target = {0, 0, 1};
  cam.fovX = DegToRad(40.0f);
  const int w = 17, h = 17;
  const View view = MakeView(cam, w, h);
  TraceOptions o = Everything(w, h);
  o.aoRadius = kInf;
  const Traced t = TraceScene(s, view, o);
  int hits = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const ray3 r = CameraRay(view, w, h, float(x) + 0.5f, float(y) + 0.5f);
      const double ex = 4.0 * r.dir.x / r.dir.z, ey = 4.0 * r.dir.y / r.dir.z;
      if (std::fabs(std::fabs(ex) - 1.0) < 0.01 || std::fabs(std::fabs(ey) - 1.0) < 0.01) continue;
      const bool hit = std::fabs(ex) < 1.0 && std::fabs(ey) < 1.0;
      if (!hit) {
        EXPECT_EQ(t.images.depth.At(x, y), 0.0f);
        EXPECT_EQ(t.images.triangle.At(x, y), -1.0f);
        EXPECT_EQ(t.images.ao.At(x, y), 0.0f);
        continue;
      }
      ++hits;
      const double want = 4.0 * double(r.dir.Mag()) / double(r.dir.z);
      EXPECT_NEAR(t.images.depth.At(x, y), want, 1e-5 * want);
      EXPECT_NEAR(t.images.normal.At(x, y, 2), -1.0f, 1e-6f);
      const float id = t.images.triangle.At(x, y);
      EXPECT_TRUE(id == 0.0f || id == 1.0f);
      EXPECT_EQ(t.images.ao.At(x, y), 1.0f);
    }
  }
  EXPECT_GT(hits, 40);
}

TEST(Tracer, CancelledFrameKeepsNoUnfinishedTile) {
  const Scene s = MakeBuiltinScene("showcase");
  const int w = 64, h = 32;
  const View view = FramedView(s, w, h);
  TraceOptions o;
  o.width = w;
  o.height = h;
  o.threads = 1;  // tiles in order: the cancel lands after the third
  o.tileSize = 16;
  const std::unique_ptr<Accel> accel = BuildAccel(s, AccelKind::Auto);
  Tracer tracer(o);
  std::atomic<bool> cancel{false};
  TraceControl control;
  int calls = 0;
  control.progress = [&](int done, int total) {
    ++calls;
    EXPECT_EQ(total, 8);
    if (done == 3) cancel = true;
  };
  control.cancel = &cancel;
  TraceImages out;
  const TraceStats stats = tracer.Render(s, *accel, view, out, &control);
  EXPECT_EQ(stats.tiles, 8);
  EXPECT_EQ(stats.tilesDone, 3);
  EXPECT_FALSE(stats.Complete());
  EXPECT_EQ(calls, 3);
  TraceImages full;
  cancel = false;
  tracer.Render(s, *accel, view, full);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int tile = (y / 16) * 4 + x / 16;
      ASSERT_EQ(out.color.At(x, y), tile < 3 ? full.color.At(x, y) : 0u) << x << "," << y;
    }
}

TEST(Tracer, DegenerateInputGivesNoNaN) {
  Scene s;
  s.materials.push_back(Material{});
  s.materials[0].reflectivity = 0.5f;
  Mesh m;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  m.positions = {{0, 0, 5},
                 {1, 0, 5},
                 {2, 0, 5},  // collinear
                 {0, 0, 5},
                 {0, 0, 5},
                 {0, 0, 5},  // one point
                 {nan, 0, 5},
                 {1, nan, 5},
                 {0, 1, nan},  // not finite
                 {-1e30f, -1e30f, 1e30f},
                 {1e30f, -1e30f, 1e30f},
                 {0, 1e30f, 1e30f},  // huge
                 {-3, -3, 8},
                 {3, -3, 8},
                 {0, 3, 8}};                              // a real one behind
  m.normals.assign(m.positions.size(), point3(0, 0, 0));  // zero normals too
  for (uint32_t i = 0; i < m.positions.size(); ++i) m.indices.push_back(i);
  m.indices.insert(m.indices.end(), {0, 1, 99});  // out of range
  Add(s, m, matrix4());
  Light l;
  l.type = LightType::Point;
  l.position = {0, 0, 1e30f};
  s.lights.push_back(l);
  Camera cam;
  cam.eye = {0, 0, 0};
  cam.target = {0, 0, 1};
  const View view = MakeView(cam, 24, 16);
  TraceOptions o = Everything(24, 16);
  auto check = [](const TraceImages& im) {
    for (const ImageF* f : {&im.depth, &im.normal, &im.triangle, &im.ao})
      for (const float v : f->data) ASSERT_TRUE(std::isfinite(v));
  };
  const Traced t = TraceScene(s, view, o);
  check(t.images);
  EXPECT_GT(t.stats.rays.hits, 0u);
  // No triangles at all.
  const Traced empty = TraceScene(Scene{}, view, o);
  check(empty.images);
  EXPECT_EQ(empty.stats.rays.hits, 0u);
  for (const uint32_t p : empty.images.color.pixels) EXPECT_EQ(p, 0xFF000000u);
}

}  // namespace
}  // namespace gimbal
