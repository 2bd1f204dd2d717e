// Every instance's triangles in world space, with the ids a hit reports: what the brute-force
// loop and the polygon BSP tree index.
#pragma once

#include <cstdint>
#include <vector>

#include "gimbal/math/hit3.hpp"
#include "gimbal/math/triangle3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal::detail {

struct WorldSoup {
  // Instance after instance, each mesh's triangles in index order. A triangle with an index out
  // of its mesh's range or a vertex that is not finite is stored as (0, 0, 0) three times, which
  // has no area and is never hit, so that every triangle keeps its place.
  std::vector<triangle3> triangles;
  // instanceFirst[i]: the index of instance i's first triangle (instances with no mesh have
  // none); one more entry holding the total at the end.
  std::vector<uint32_t> instanceFirst;

  // Writes the instance and the triangle within its mesh of soup triangle `i` into `h`.
  void Identify(uint32_t i, hit3& h) const;
};

WorldSoup GatherWorld(const Scene& scene);

}  // namespace gimbal::detail
