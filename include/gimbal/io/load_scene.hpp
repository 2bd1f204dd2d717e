// One entry point for every scene form the command line accepts: built-in scenes
// ("builtin:showcase", BuiltinSceneNames()), scene files (scene.json), Quake III levels
// ("path/level.bsp" or "path/pak.pk3:maps/level.bsp").
#pragma once

#include <optional>
#include <string>

#include "gimbal/io/quake3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

struct SceneLoadOptions {
  Quake3Options quake3;
};

// What a load found beyond the scene itself.
struct SceneLoadReport {
  std::string format;  // "builtin", "scene-file", "quake3"
  double seconds = 0.0;
  std::optional<Quake3Stats> quake3;
};

// Throws LoadError naming `spec` when the form is not recognized or the file is bad.
Scene LoadScene(const std::string& spec, const SceneLoadOptions& options = {},
                SceneLoadReport* report = nullptr);

}  // namespace gimbal
