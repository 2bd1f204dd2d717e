// One entry point for every scene form the command line accepts: built-in scenes
// ("builtin:showcase", BuiltinSceneNames()), scene files (scene.json), mesh files through
// Assimp (.obj .ply .3ds .gltf .glb .fbx .stl .dae .off), Quake III levels
// ("path/level.bsp" or "path/pak.pk3:maps/level.bsp").
#pragma once

#include <optional>
#include <string>

#include "gimbal/io/mesh_file.hpp"
#include "gimbal/io/quake3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

struct SceneLoadOptions {
  MeshFileOptions mesh;
  Quake3Options quake3;
};

// What a load found beyond the scene itself.
struct SceneLoadReport {
  std::string format;  // "builtin", "scene-file", "mesh", "quake3"
  double seconds = 0.0;
  std::optional<Quake3Stats> quake3;
  std::optional<MeshFileStats> mesh;
};

// Throws LoadError naming `spec` when the form is not recognized or the file is bad.
Scene LoadScene(const std::string& spec, const SceneLoadOptions& options = {},
                SceneLoadReport* report = nullptr);

}  // namespace gimbal
