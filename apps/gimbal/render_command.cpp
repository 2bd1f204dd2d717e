// `gimbal render SCENE --out FILE.png`: the rasterizer from the command line. Several shading
// models given as a list (--shading flat,gouraud,phong) are drawn side by side in one image.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/bsp/painter.hpp"
#include "gimbal/io/image.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/raster/renderer.hpp"

namespace gimbal::cli {
namespace {

constexpr float kDegrees = std::numbers::pi_v<float> / 180.0f;
// --shading and --cull name the enums' values in order (Choice).
const std::vector<std::string> kShadingNames = {"flat", "gouraud", "phong", "depth", "normals"};
static_assert(int(Shading::Flat) == 0 && int(Shading::Gouraud) == 1 && int(Shading::Phong) == 2 &&
              int(Shading::Depth) == 3 && int(Shading::Normals) == 4);
static_assert(int(CullMode::None) == 0 && int(CullMode::CW) == 1 && int(CullMode::CCW) == 2);

struct Options {
  std::string scene, out, stats, depthOut;
  std::vector<int> size = {1280, 720};
  std::vector<Shading> shading = {Shading::Gouraud};
  std::vector<float> eye, at, up, ambient, background = {0, 0, 0};
  std::vector<std::string> lights;
  float fov = 0.0f, zNear = 0.0f, zFar = 0.0f;
  CullMode cull = CullMode::CCW;
  int threads = 0, frames = 1, patchLevel = Quake3Options{}.patchLevel;
  float overbright = Quake3Options{}.overbright;
  bool noTextures = false, noLocalViewer = false;
  int order = 0;  // kOrderNames
};

// --order: the z-buffer, or the painter's algorithm through a BSP tree (bsp/painter.hpp).
const std::vector<std::string> kOrderNames = {"zbuffer", "bsp"};

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(s);
  while (std::getline(in, part, sep)) parts.push_back(part);
  if (!s.empty() && s.back() == sep) parts.emplace_back();
  return parts;
}

float ParseFloat(const std::string& s, const std::string& what) {
  const std::optional<double> d = ParseNumber(s);
  const float v = d ? static_cast<float>(*d) : 0.0f;
  if (!d || !std::isfinite(v)) throw Failure(what + ": '" + s + "' is not a finite number");
  return v;
}

std::vector<float> ParseFloats(const std::string& s, size_t count, const std::string& what) {
  const std::vector<std::string> parts = Split(s, ',');
  if (parts.size() != count)
    throw Failure(what + ": expected " + std::to_string(count) + " comma-separated numbers, got '" +
                  s + "'");
  std::vector<float> v;
  for (const std::string& p : parts) v.push_back(ParseFloat(p, what));
  return v;
}

point3 ParsePoint(const std::string& s, const std::string& what) {
  const auto v = ParseFloats(s, 3, what);
  return {v[0], v[1], v[2]};
}

color4 ParseColor(const std::string& s, const std::string& what) {
  const auto v = ParseFloats(s, 3, what);
  return {v[0], v[1], v[2], 1.0f};
}

point3 Point(const std::vector<float>& v) { return {v[0], v[1], v[2]}; }
color4 Color(const std::vector<float>& v) { return {v[0], v[1], v[2], 1.0f}; }

// dir:DX,DY,DZ[:R,G,B]   point:X,Y,Z[:R,G,B[:RANGE[:A0,A1,A2]]]
// spot:X,Y,Z:DX,DY,DZ:THETA,PHI[:R,G,B] (cone angles in degrees)
Light ParseLight(const std::string& spec) {
  const std::string what = "--light " + spec;
  const std::vector<std::string> f = Split(spec, ':');
  Light l;
  auto colour = [&](size_t i) {
    if (f.size() > i) l.diffuse = l.specular = ParseColor(f[i], what);
  };
  if (f.size() >= 2 && f.size() <= 3 && f[0] == "dir") {
    l.type = LightType::Directional;
    l.direction = ParsePoint(f[1], what);
    if (l.direction.MagSquared() == 0.0f) throw Failure(what + ": the direction is zero");
    colour(2);
  } else if (f.size() >= 2 && f.size() <= 5 && f[0] == "point") {
    l.type = LightType::Point;
    l.position = ParsePoint(f[1], what);
    colour(2);
    if (f.size() > 3) l.range = ParseFloat(f[3], what);
    if (f.size() > 4) {
      const auto a = ParseFloats(f[4], 3, what);
      l.attenuation0 = a[0];
      l.attenuation1 = a[1];
      l.attenuation2 = a[2];
    }
  } else if (f.size() >= 4 && f.size() <= 5 && f[0] == "spot") {
    l.type = LightType::Spot;
    l.position = ParsePoint(f[1], what);
    l.direction = ParsePoint(f[2], what);
    if (l.direction.MagSquared() == 0.0f) throw Failure(what + ": the direction is zero");
    const auto cone = ParseFloats(f[3], 2, what);
    l.theta = cone[0] * kDegrees;
    l.phi = cone[1] * kDegrees;
    if (!(l.theta >= 0.0f && l.theta <= l.phi && l.phi <= std::numbers::pi_v<float>))
      throw Failure(what + ": need 0 <= THETA <= PHI <= 180 degrees");
    colour(4);
  } else {
    throw Failure(what +
                  ": expected dir:DX,DY,DZ[:R,G,B], point:X,Y,Z[:R,G,B[:RANGE[:A0,A1,A2]]] or "
                  "spot:X,Y,Z:DX,DY,DZ:THETA,PHI[:R,G,B]");
  }
  return l;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int Run(const Options& o) {
  const int width = o.size[0], height = o.size[1];
  const std::vector<Shading>& models = o.shading;
  std::string shadingText;
  for (const Shading m : models)
    shadingText += (shadingText.empty() ? "" : ",") + kShadingNames[size_t(m)];
  if (int64_t(width) * int64_t(models.size()) > 16384)
    throw Failure("--shading: the side-by-side image would be wider than 16384 pixels");

  SceneLoadOptions load;
  load.quake3.patchLevel = o.patchLevel;
  load.quake3.overbright = o.overbright;
  load.quake3.loadTextures = !o.noTextures;
  SceneLoadReport report;
  const Scene scene = LoadScene(o.scene, load, &report);
  const bool painter = o.order == 1;
  // --order bsp: the tree and its piece mesh once per run; the order per frame, timed with it.
  BspTree tree;
  PainterMesh pieces;
  double bspMs = 0.0;
  if (painter) {
    const auto t0 = std::chrono::steady_clock::now();
    tree = BspTree::Build(scene);
    pieces = PainterMesh::Build(scene, tree);
    bspMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  const Scene& drawn = painter ? pieces.scene : scene;

  // The camera: the scene's first, or one framing its bounds; options override its fields.
  Camera camera = !scene.cameras.empty() ? scene.cameras.front()
                                         : FramingCamera(scene, 60.0f * kDegrees, width, height);
  if (!o.eye.empty()) camera.eye = Point(o.eye);
  if (!o.at.empty()) camera.target = Point(o.at);
  if (!o.up.empty()) camera.up = Point(o.up);
  if (o.fov != 0.0f) camera.fovX = o.fov * kDegrees;
  if (o.zNear != 0.0f) camera.zNear = o.zNear;
  if (o.zFar != 0.0f) camera.zFar = o.zFar;
  if (!(camera.zNear > 0.0f && camera.zFar > camera.zNear))
    throw Failure("--near/--far: need 0 < near < far");
  if ((camera.target - camera.eye).MagSquared() == 0.0f)
    throw Failure("--eye/--at: the eye and the target coincide");

  // Lights: the options', else the scene's, else a white directional light from the camera.
  std::vector<Light> lights;
  for (const std::string& spec : o.lights) lights.push_back(ParseLight(spec));
  if (lights.empty()) lights = scene.lights;
  if (lights.empty()) {
    Light l;
    l.direction = (camera.target - camera.eye).Normalized();
    lights.push_back(l);
  }
  const color4 ambient = o.ambient.empty() ? scene.ambient : Color(o.ambient);

  RenderOptions ro;
  ro.width = width;
  ro.height = height;
  ro.cull = o.cull;
  ro.background = Color(o.background);
  ro.threads = o.threads;
  ro.textures = !o.noTextures;
  ro.lighting.localViewer = !o.noLocalViewer;
  ro.depthTest = !painter;
  const View view = MakeView(camera, width, height);

  Image sheet(width * static_cast<int>(models.size()), height);
  ImageF depth;
  std::vector<double> frameMs;
  std::array<std::vector<double>, 3> stageMs;  // vertex, setup, tiles: per frame
  std::vector<double> orderMs;                 // --order bsp: the back-to-front list
  std::vector<uint32_t> order;
  RenderStats stats;
  int threads = 0;
  for (size_t m = 0; m < models.size(); ++m) {
    ro.shading = models[m];
    Renderer renderer(ro);
    threads = renderer.ThreadCount();
    Image image;
    for (int f = 0; f < o.frames; ++f) {
      const auto t0 = std::chrono::steady_clock::now();
      if (painter) {
        pieces.Order(tree, camera.eye, order);
        orderMs.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
      }
      renderer.Render(drawn, view, lights, ambient, image,
                      m == 0 && !o.depthOut.empty() ? &depth : nullptr, &stats);
      const auto t1 = std::chrono::steady_clock::now();
      frameMs.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      stageMs[0].push_back(stats.vertexMs);
      stageMs[1].push_back(stats.setupMs);
      stageMs[2].push_back(stats.tileMs);
    }
    for (int y = 0; y < height; ++y)
      std::copy_n(image.pixels.begin() + ptrdiff_t(y) * width, width,
                  sheet.pixels.begin() + ptrdiff_t(y) * sheet.width + ptrdiff_t(m) * width);
  }
  WritePng(o.out, sheet);
  if (!o.depthOut.empty()) WritePfm(o.depthOut, depth);

  const double best = *std::min_element(frameMs.begin(), frameMs.end());
  const double median = Median(frameMs);
  std::printf("%s: %dx%d, %s, %zu triangles, %d threads, frame %.2f ms best, %.2f ms median\n",
              o.out.c_str(), sheet.width, height, shadingText.c_str(), scene.TriangleCount(),
              threads, best, median);
  if (!o.stats.empty()) {
    nlohmann::json j = {
        {"scene", o.scene},
        {"shading", shadingText},
        {"triangles", scene.TriangleCount()},
        {"triangles_drawn", stats.trianglesDrawn},
        {"triangles_clipped", stats.trianglesClipped},
        {"triangles_culled", stats.trianglesCulled},
        {"pixels_shaded", stats.pixelsShaded},
        {"last_frame_stage_ms",
         {{"vertex", stats.vertexMs}, {"setup", stats.setupMs}, {"tiles", stats.tileMs}}},
        {"stage_ms_median",
         {{"vertex", Median(stageMs[0])},
          {"setup", Median(stageMs[1])},
          {"tiles", Median(stageMs[2])}}},
        {"last_frame_streaming_stores", stats.streamingStores},
        {"width", width},
        {"height", height},
        {"threads", threads},
        {"frames", o.frames},
        {"frame_ms_best", best},
        {"frame_ms_median", median},
        {"load_ms", report.seconds * 1000.0},
        {"order", kOrderNames[size_t(o.order)]},
    };
    if (painter) {
      j["bsp_ms"] = bspMs;  // the tree and the piece mesh, once
      j["bsp_pieces"] = tree.Polygons().size();
      j["bsp_junction_vertices"] = pieces.junctionVertices;
      j["piece_triangles"] = drawn.TriangleCount();
      j["order_ms_median"] = Median(orderMs);  // per frame, inside frame_ms
    }
    std::ofstream file(o.stats);
    file << j.dump(2) << "\n";
    if (!file) throw Failure(o.stats + ": cannot write the statistics");
  }
  return 0;
}

}  // namespace

Action SetupRender(CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.add_option("scene", o->scene,
                 "builtin:NAME, scene.json, a mesh file, level.bsp or pak.pk3:maps/level.bsp")
      ->required();
  app.add_option("--out", o->out, "PNG file to write")->required();
  AddSizeOption(app, "--size", o->size, 16384, "Image size (per shading model)");
  app.add_option("--shading", o->shading,
                 "flat, gouraud, phong, depth or normals; a comma-separated list draws them side "
                 "by side")
      ->delimiter(',')
      ->transform(Choice(kShadingNames))
      ->default_str("gouraud");
  AddTripleOption(app, "--eye", o->eye, "Camera position X,Y,Z (world frame after import)");
  AddTripleOption(app, "--at", o->at, "Camera target X,Y,Z");
  AddTripleOption(app, "--up", o->up, "Camera up X,Y,Z");
  app.add_option("--fov", o->fov, "Horizontal field of view in degrees")
      ->check(OpenRange(0.0, 180.0));
  app.add_option("--near", o->zNear, "Near plane distance")->check(Positive());
  app.add_option("--far", o->zFar, "Far plane distance")->check(Positive());
  app.add_option("--light", o->lights,
                 "dir:DX,DY,DZ[:R,G,B] | point:X,Y,Z[:R,G,B[:RANGE[:A0,A1,A2]]] | "
                 "spot:X,Y,Z:DX,DY,DZ:THETA,PHI[:R,G,B] (repeatable; directions are the way the "
                 "light travels, cone angles in degrees; default: the scene's lights, else a white "
                 "directional light from the camera)");
  AddTripleOption(app, "--ambient", o->ambient, "Global ambient R,G,B (default: the scene's)");
  AddTripleOption(app, "--background", o->background, "Background R,G,B");
  app.add_option("--cull", o->cull, "Cull none, cw or ccw (screen winding)")
      ->transform(Choice({"none", "cw", "ccw"}))  // CullMode's order
      ->default_str("ccw");
  app.add_option("--threads", o->threads, "Threads (0: the cores this process may run on)")
      ->capture_default_str()
      ->check(IntegerIn(0, 1024));
  app.add_option("--frames", o->frames, "Render N times, for timing")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000000));
  app.add_option("--stats", o->stats, "Write statistics as JSON to this file");
  app.add_option("--depth", o->depthOut, "Write the z-buffer of the first model as PFM");
  app.add_option("--patch-level", o->patchLevel, "Quake III patch tessellation (1..64)")
      ->capture_default_str()
      ->check(IntegerIn(1, 64));
  app.add_option("--overbright", o->overbright, "Quake III lightmap factor")
      ->capture_default_str()
      ->check(NonNegative());
  app.add_option("--order", o->order,
                 "zbuffer, or bsp: the painter's algorithm, back to front through a BSP tree "
                 "of the scene (built once) with the depth test off")
      ->transform(Choice(kOrderNames))
      ->default_str("zbuffer");
  app.add_flag("--no-textures", o->noTextures, "Draw without textures and lightmaps");
  app.add_flag("--no-local-viewer", o->noLocalViewer,
               "Specular with the constant camera axis (D3DRS_LOCALVIEWER off)");
  return [o] { return Run(*o); };
}

}  // namespace gimbal::cli
