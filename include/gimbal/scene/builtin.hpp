// Built-in scenes made from the primitive generators, for tests, demos and benchmarks that need
// no files on disk.
//
//   "showcase"  a 12 x 12 floor with a sphere, a box, a torus, a cylinder, a cone and the Utah
//               teapot (1.2 high, spout toward +x) standing on it apart from one another, one
//               light of each kind (directional, point, spot), global ambient, a camera looking
//               slightly down with fovX 60 degrees.
//   "cornell"   the Cornell box: the classic 555-unit box scaled by 0.01 (5.55 units on a
//               side), open toward -z, floor at y = 0, red wall on the left (-x), green on the
//               right (+x), a short and a tall box rotated about 17 degrees, an emissive ceiling
//               quad with a point light just below it, camera at the open front with the classic
//               fovX of 39.3 degrees.
//   "cube"      one unit cube at the origin, one directional light and a camera.
//
// Each object is one Mesh (one MeshRange) and one Instance placing it in the world.
#pragma once

#include <string>
#include <vector>

#include "gimbal/scene/scene.hpp"

namespace gimbal {

// The names MakeBuiltinScene accepts, in a fixed order.
std::vector<std::string> BuiltinSceneNames();

// Builds the named scene. Throws LoadError for file "builtin:NAME" when the name is unknown; the
// message lists the known names.
Scene MakeBuiltinScene(const std::string& name);

}  // namespace gimbal
