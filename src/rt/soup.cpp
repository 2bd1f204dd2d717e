#include "soup.hpp"

#include <algorithm>
#include <cmath>

#include "gimbal/core/check.hpp"

namespace gimbal::detail {

namespace {
bool Finite(const point3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}
}  // namespace

WorldSoup GatherWorld(const Scene& scene) {
  WorldSoup soup;
  soup.instanceFirst.reserve(scene.instances.size() + 1);
  for (const Instance& inst : scene.instances) {
    soup.instanceFirst.push_back(uint32_t(soup.triangles.size()));
    if (inst.mesh < 0 || size_t(inst.mesh) >= scene.meshes.size()) continue;
    const Mesh& m = scene.meshes[size_t(inst.mesh)];
    const size_t n = m.positions.size();
    GIMBAL_CHECK(soup.triangles.size() + m.TriangleCount() < hit3::kNoId);
    for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
      const uint32_t* idx = m.indices.data() + t;
      triangle3 tri;
      if (idx[0] < n && idx[1] < n && idx[2] < n) {
        tri = triangle3(m.positions[idx[0]] * inst.world, m.positions[idx[1]] * inst.world,
                        m.positions[idx[2]] * inst.world);
        if (!Finite(tri.a) || !Finite(tri.b) || !Finite(tri.c)) tri = triangle3();
      }
      soup.triangles.push_back(tri);
    }
  }
  soup.instanceFirst.push_back(uint32_t(soup.triangles.size()));
  return soup;
}

void WorldSoup::Identify(uint32_t i, hit3& h) const {
  // The last instance whose first triangle is at or before i and that holds any.
  const auto it = std::upper_bound(instanceFirst.begin(), instanceFirst.end() - 1, i);
  const size_t instance = size_t(it - instanceFirst.begin()) - 1;
  h.instance = uint32_t(instance);
  h.primitive = i - instanceFirst[instance];
}

}  // namespace gimbal::detail
