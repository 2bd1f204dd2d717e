// Scene-form dispatch.
#include "gimbal/io/load_scene.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>

#include "gimbal/core/error.hpp"
#include "gimbal/io/scene_file.hpp"
#include "gimbal/scene/builtin.hpp"

namespace gimbal {
namespace {

bool EndsWith(std::string s, const std::string& suffix) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

Scene LoadScene(const std::string& spec, const SceneLoadOptions& options, SceneLoadReport* report) {
  const auto start = std::chrono::steady_clock::now();
  SceneLoadReport local;
  SceneLoadReport& r = report ? *report : local;
  Scene scene;
  if (spec.rfind("builtin:", 0) == 0) {
    r.format = "builtin";
    scene = MakeBuiltinScene(spec.substr(8));
  } else if (EndsWith(spec, ".json")) {
    r.format = "scene-file";
    scene = LoadSceneFile(spec);
  } else if (IsMeshFileExtension(spec)) {
    r.format = "mesh";
    r.mesh.emplace();
    scene = LoadMeshFile(spec, options.mesh, &*r.mesh);
  } else if (EndsWith(spec, ".bsp")) {
    r.format = "quake3";
    r.quake3.emplace();
    scene = LoadQuake3(spec, options.quake3, &*r.quake3);
  } else {
    throw LoadError(
        spec, "unknown scene form (expected scene.json, level.bsp or pak.pk3:maps/level.bsp)");
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return scene;
}

}  // namespace gimbal
