// `gimbal render SCENE --out FILE.png`: the rasterizer from the command line. Several shading
// models given as a list (--shading flat,gouraud,phong) are drawn side by side in one image.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "frame_options.hpp"
#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/bsp/painter.hpp"
#include "gimbal/io/image.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/raster/renderer.hpp"

namespace gimbal::cli {
// Named after the file: the command line builds as one unity source.
namespace render_command {
namespace {

// --shading and --cull name the enums' values in order (Choice).
const std::vector<std::string> kShadingNames = {"flat", "gouraud", "phong", "depth", "normals"};
static_assert(int(Shading::Flat) == 0 && int(Shading::Gouraud) == 1 && int(Shading::Phong) == 2 &&
              int(Shading::Depth) == 3 && int(Shading::Normals) == 4);
static_assert(int(CullMode::None) == 0 && int(CullMode::CW) == 1 && int(CullMode::CCW) == 2);

struct Options {
  std::string scene, out, stats, depthOut;
  FrameOptions view;
  std::vector<Shading> shading = {Shading::Gouraud};
  float zNear = 0.0f, zFar = 0.0f;
  CullMode cull = CullMode::CCW;
  int order = 0;  // kOrderNames
};

// --order: the z-buffer, or the painter's algorithm through a BSP tree (bsp/painter.hpp).
const std::vector<std::string> kOrderNames = {"zbuffer", "bsp"};

int Run(const Options& o) {
  const int width = o.view.size[0], height = o.view.size[1];
  const std::vector<Shading>& models = o.shading;
  std::string shadingText;
  for (const Shading m : models)
    shadingText += (shadingText.empty() ? "" : ",") + kShadingNames[size_t(m)];
  if (int64_t(width) * int64_t(models.size()) > 16384)
    throw Failure("--shading: the side-by-side image would be wider than 16384 pixels");

  SceneLoadReport report;
  const Scene scene = LoadFrameScene(o.scene, o.view, &report);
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

  // The camera (frame_options.hpp); --near and --far set its planes.
  Camera camera = MakeCamera(scene, o.view);
  if (o.zNear != 0.0f) camera.zNear = o.zNear;
  if (o.zFar != 0.0f) camera.zFar = o.zFar;
  if (!(camera.zNear > 0.0f && camera.zFar > camera.zNear))
    throw Failure("--near/--far: need 0 < near < far");
  const std::vector<Light> lights = MakeLights(scene, camera, o.view);
  const color4 ambient = MakeAmbient(scene, o.view);

  RenderOptions ro;
  ro.width = width;
  ro.height = height;
  ro.cull = o.cull;
  ro.background = Color(o.view.background);
  ro.threads = o.view.threads;
  ro.textures = !o.view.noTextures;
  ro.lighting.localViewer = !o.view.noLocalViewer;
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
    for (int f = 0; f < o.view.frames; ++f) {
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
  // Quake III levels: the game's gamma ramp on the way to the screen (quake3.hpp).
  ApplyFrameBrightness(sheet, report, o.view);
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
        {"frames", o.view.frames},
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
}  // namespace render_command

Action SetupRender(CLI::App& app) {
  using namespace render_command;
  auto o = std::make_shared<Options>();
  app.add_option("scene", o->scene,
                 "builtin:NAME, scene.json, a mesh file, level.bsp or pak.pk3:maps/level.bsp")
      ->required();
  app.add_option("--out", o->out, "PNG file to write")->required();
  AddFrameOptions(app, o->view, "Image size (per shading model)");
  app.add_option("--shading", o->shading,
                 "flat, gouraud, phong, depth or normals; a comma-separated list draws them side "
                 "by side")
      ->delimiter(',')
      ->transform(Choice(kShadingNames))
      ->default_str("gouraud");
  app.add_option("--near", o->zNear, "Near plane distance")->check(Positive());
  app.add_option("--far", o->zFar, "Far plane distance")->check(Positive());
  app.add_option("--cull", o->cull, "Cull none, cw or ccw (screen winding)")
      ->transform(Choice({"none", "cw", "ccw"}))  // CullMode's order
      ->default_str("ccw");
  app.add_option("--stats", o->stats, "Write statistics as JSON to this file");
  app.add_option("--depth", o->depthOut, "Write the z-buffer of the first model as PFM");
  app.add_option("--order", o->order,
                 "zbuffer, or bsp: the painter's algorithm, back to front through a BSP tree "
                 "of the scene (built once) with the depth test off")
      ->transform(Choice(kOrderNames))
      ->default_str("zbuffer");
  return [o] { return Run(*o); };
}

}  // namespace gimbal::cli
