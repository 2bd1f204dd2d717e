// `gimbal pipeline`: the seed's transformation pipeline for a built-in cube, printed stage by
// stage: object -> world -> view -> clip -> divide by w -> screen.
#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "commands.hpp"
#include "gimbal/math/math.hpp"

namespace gimbal::cli {
// Named after the file: the command line builds as one unity source.
namespace pipeline_command {
namespace {

struct Options {
  std::vector<int> size = {640, 480};
  float fovDegrees = 90.0f;
};

void PrintMatrix(const char* name, const matrix4& m) {
  std::printf("%s\n", name);
  for (int r = 0; r < 4; ++r)
    std::printf("  %10.4f %10.4f %10.4f %10.4f\n", double(m(r, 0)) + 0.0, double(m(r, 1)) + 0.0,
                double(m(r, 2)) + 0.0, double(m(r, 3)) + 0.0);  // + 0.0: no "-0.0000"
}

int Run(const Options& o) {
  const int width = o.size[0], height = o.size[1];

  const float w = static_cast<float>(width), h = static_cast<float>(height);
  // The cube turns 30 degrees about y and 20 about x, then sits 5 units ahead of the origin.
  const matrix4 world = matrix4::YRot(DegToRad(30.0f)) * matrix4::XRot(DegToRad(20.0f)) *
                        matrix4::Translation({0.0f, 0.5f, 5.0f});
  const point3 eye{0.0f, 2.0f, -1.0f}, target{0.0f, 0.5f, 5.0f};
  const matrix4 view = matrix4::CameraLookAt(eye, target, point3::UnitY);
  const matrix4 projection =
      matrix4::ProjectionHorizontalFov(DegToRad(o.fovDegrees), w, h, 0.1f, 100.0f);
  const matrix4 viewport = matrix4::Viewport(w, h);

  std::printf(
      "gimbal pipeline: a unit cube (corners at +-1) seen by a camera at %s looking at %s\n",
      "(0, 2, -1)", "(0, 0.5, 5)");
  std::printf(
      "row vectors (v * M), left-handed, depth in [0, 1], %dx%d viewport, "
      "horizontal fov %.1f degrees\n\n",
      width, height, double(o.fovDegrees));
  PrintMatrix("world = YRot(30deg) * XRot(20deg) * Translation(0, 0.5, 5)", world);
  PrintMatrix("view = CameraLookAt(eye, target, +y)", view);
  PrintMatrix("projection = ProjectionHorizontalFov(fov, W, H, 0.1, 100)", projection);
  PrintMatrix("viewport = Viewport(W, H)", viewport);

  std::printf("\n%-22s %-26s %-26s %-34s %s\n", "object", "world", "view", "clip (x, y, z, w)",
              "screen (x, y, depth)");
  const matrix4 viewProjection = view * projection;
  for (int i = 0; i < 8; ++i) {
    const point3 object{(i & 1) ? 1.0f : -1.0f, (i & 2) ? 1.0f : -1.0f, (i & 4) ? 1.0f : -1.0f};
    const point3 inWorld = object * world;
    const point3 inView = inWorld * view;
    const point4 clip = point4(inWorld, 1.0f) * viewProjection;
    const bool visible = clip.w > 0.0f && -clip.w <= clip.x && clip.x <= clip.w &&
                         -clip.w <= clip.y && clip.y <= clip.w && 0.0f <= clip.z &&
                         clip.z <= clip.w;
    const point3 screen = clip.Project() * viewport;
    std::printf(
        "(%4.0f, %4.0f, %4.0f)     (%6.3f, %6.3f, %6.3f)  (%6.3f, %6.3f, %6.3f)  "
        "(%6.3f, %6.3f, %6.3f, %6.3f)  (%7.2f, %7.2f, %.4f)%s\n",
        double(object.x), double(object.y), double(object.z), double(inWorld.x), double(inWorld.y),
        double(inWorld.z), double(inView.x), double(inView.y), double(inView.z), double(clip.x),
        double(clip.y), double(clip.z), double(clip.w), double(screen.x), double(screen.y),
        double(screen.z), visible ? "" : "  (outside the view volume)");
  }
  return 0;
}

}  // namespace
}  // namespace pipeline_command

Action SetupPipeline(CLI::App& app) {
  using namespace pipeline_command;
  auto options = std::make_shared<Options>();
  AddSizeOption(app, "--size", options->size, 65536, "Viewport size");
  app.add_option("--fov", options->fovDegrees, "Horizontal field of view in degrees")
      ->capture_default_str()
      ->check(OpenRange(0.0, 180.0));
  return [options] { return Run(*options); };
}

}  // namespace gimbal::cli
