// gimbal's scene file: JSON naming objects (any scene form LoadScene accepts: mesh files,
// levels, builtin:NAME) with transforms and materials, plus lights, cameras and the ambient
// colour. Paths are relative to the file. Angles are in degrees. examples/showcase.json shows
// every field; the reader rejects unknown fields so that typos do not pass silently.
#pragma once

#include <string>

#include "gimbal/scene/scene.hpp"

namespace gimbal {

// Throws LoadError "FILE: /json/pointer: what is wrong" (or "at offset N" for syntax errors).
Scene LoadSceneFile(const std::string& path);
// The same from text already in memory; `name` is used in errors and `baseDir` resolves paths.
Scene ParseSceneFile(const std::string& name, const std::string& text, const std::string& baseDir);

}  // namespace gimbal
