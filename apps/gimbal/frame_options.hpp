// What `gimbal render` and `gimbal trace` share: the scene's loading options, the image size,
// the camera, the lights and the threads, declared and read in one place so that both commands
// give them the same meaning.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "gimbal/io/load_scene.hpp"
#include "gimbal/scene/scene.hpp"
#include "gimbal/shade/image.hpp"

namespace gimbal::cli {

struct FrameOptions {
  std::vector<int> size = {1280, 720};
  std::vector<float> eye, at, up, ambient, background = {0, 0, 0};
  std::vector<std::string> lights;
  float fov = 0.0f;
  int threads = 0, frames = 1, patchLevel = Quake3Options{}.patchLevel;
  float overbright = Quake3Options{}.overbright;
  float gamma = 1.0f;      // Quake III's r_gamma
  int overbrightBits = 1;  // Quake III's r_overBrightBits
  bool noTextures = false, noLocalViewer = false;
};

// Declares --size, --eye, --at, --up, --fov, --light, --ambient, --background, --threads,
// --frames, --patch-level, --overbright, --overbright-bits, --gamma, --no-textures and
// --no-local-viewer. `sizeHelp` is
// --size's text.
void AddFrameOptions(CLI::App& app, FrameOptions& o, const std::string& sizeHelp);

// The scene at `path` with the options' Quake III settings.
Scene LoadFrameScene(const std::string& path, const FrameOptions& o, SceneLoadReport* report);
// The camera: the scene's first, or one framing its bounds (60 degrees); the options override
// its eye, target, up and field of view. Throws Failure when the eye and the target coincide.
// Quake III levels: the game's gamma ramp on the way to the screen (quake3.hpp), with the
// options' --overbright-bits and --gamma; other scenes are left alone.
void ApplyFrameBrightness(Image& image, const SceneLoadReport& report, const FrameOptions& o);
Camera MakeCamera(const Scene& scene, const FrameOptions& o);
// The options' lights, else the scene's, else a white directional light along the camera's axis.
std::vector<Light> MakeLights(const Scene& scene, const Camera& camera, const FrameOptions& o);
// The options' global ambient, else the scene's.
color4 MakeAmbient(const Scene& scene, const FrameOptions& o);

color4 Color(const std::vector<float>& v);  // R,G,B with alpha 1
double Median(std::vector<double> v);

}  // namespace gimbal::cli
