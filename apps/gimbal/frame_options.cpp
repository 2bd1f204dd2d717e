#include "frame_options.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>

#include "commands.hpp"
#include "gimbal/shade/view.hpp"

namespace gimbal::cli {
namespace {

constexpr float kDegrees = std::numbers::pi_v<float> / 180.0f;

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

}  // namespace

void AddFrameOptions(CLI::App& app, FrameOptions& o, const std::string& sizeHelp) {
  AddSizeOption(app, "--size", o.size, 16384, sizeHelp);
  AddTripleOption(app, "--eye", o.eye, "Camera position X,Y,Z (world frame after import)");
  AddTripleOption(app, "--at", o.at, "Camera target X,Y,Z");
  AddTripleOption(app, "--up", o.up, "Camera up X,Y,Z");
  app.add_option("--fov", o.fov, "Horizontal field of view in degrees")
      ->check(OpenRange(0.0, 180.0));
  app.add_option("--light", o.lights,
                 "dir:DX,DY,DZ[:R,G,B] | point:X,Y,Z[:R,G,B[:RANGE[:A0,A1,A2]]] | "
                 "spot:X,Y,Z:DX,DY,DZ:THETA,PHI[:R,G,B] (repeatable; directions are the way the "
                 "light travels, cone angles in degrees; default: the scene's lights, else a white "
                 "directional light from the camera)");
  AddTripleOption(app, "--ambient", o.ambient, "Global ambient R,G,B (default: the scene's)");
  AddTripleOption(app, "--background", o.background, "Background R,G,B");
  app.add_option("--threads", o.threads, "Threads (0: the cores this process may run on)")
      ->capture_default_str()
      ->check(IntegerIn(0, 1024));
  app.add_option("--frames", o.frames, "Render N times, for timing")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000000));
  app.add_option("--patch-level", o.patchLevel, "Quake III patch tessellation (1..64)")
      ->capture_default_str()
      ->check(IntegerIn(1, 64));
  app.add_option("--overbright", o.overbright,
                 "Quake III lightmap factor, the game's 2^(r_mapOverBrightBits - "
                 "r_overBrightBits)")
      ->capture_default_str()
      ->check(NonNegative());
  app.add_option("--overbright-bits", o.overbrightBits,
                 "Quake III r_overBrightBits: unlit surfaces drawn at 1/2^B, then the frame "
                 "multiplied by 2^B (clamped), with --gamma: min(255, 2^B 255 (c/255)^(1/G))")
      ->capture_default_str()
      ->check(IntegerIn(0, 8));
  app.add_option("--gamma", o.gamma, "Quake III r_gamma, applied to levels with the ramp above")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--no-textures", o.noTextures, "Draw without textures and lightmaps");
  app.add_flag("--no-local-viewer", o.noLocalViewer,
               "Specular with the constant camera axis (D3DRS_LOCALVIEWER off)");
}

Scene LoadFrameScene(const std::string& path, const FrameOptions& o, SceneLoadReport* report) {
  SceneLoadOptions load;
  load.quake3.patchLevel = o.patchLevel;
  load.quake3.overbright = o.overbright;
  load.quake3.identityLight = 1.0f / float(1 << o.overbrightBits);
  load.quake3.loadTextures = !o.noTextures;
  return LoadScene(path, load, report);
}

void ApplyFrameBrightness(Image& image, const SceneLoadReport& report, const FrameOptions& o) {
  if (report.quake3) ApplyGammaRamp(image, o.gamma, o.overbrightBits);
}

Camera MakeCamera(const Scene& scene, const FrameOptions& o) {
  const int width = o.size[0], height = o.size[1];
  Camera camera = !scene.cameras.empty() ? scene.cameras.front()
                                         : FramingCamera(scene, 60.0f * kDegrees, width, height);
  if (!o.eye.empty()) camera.eye = Point(o.eye);
  if (!o.at.empty()) camera.target = Point(o.at);
  if (!o.up.empty()) camera.up = Point(o.up);
  if (o.fov != 0.0f) camera.fovX = o.fov * kDegrees;
  if ((camera.target - camera.eye).MagSquared() == 0.0f)
    throw Failure("--eye/--at: the eye and the target coincide");
  return camera;
}

std::vector<Light> MakeLights(const Scene& scene, const Camera& camera, const FrameOptions& o) {
  std::vector<Light> lights;
  for (const std::string& spec : o.lights) lights.push_back(ParseLight(spec));
  if (lights.empty()) lights = scene.lights;
  if (lights.empty()) {
    Light l;
    l.direction = (camera.target - camera.eye).Normalized();
    lights.push_back(l);
  }
  return lights;
}

color4 MakeAmbient(const Scene& scene, const FrameOptions& o) {
  return o.ambient.empty() ? scene.ambient : Color(o.ambient);
}

color4 Color(const std::vector<float>& v) { return {v[0], v[1], v[2], 1.0f}; }

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace gimbal::cli
