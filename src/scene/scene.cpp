// Scene measures and texture mips.
#include "gimbal/scene/scene.hpp"

#include <algorithm>

namespace gimbal {

void Texture::BuildMips() {
  if (levels.empty()) return;
  levels.resize(1);
  while (levels.back().width > 1 || levels.back().height > 1) {
    const Level& src = levels.back();
    Level dst;
    dst.width = std::max(1, src.width / 2);
    dst.height = std::max(1, src.height / 2);
    dst.texels.resize(size_t(dst.width) * dst.height);
    for (int y = 0; y < dst.height; ++y) {
      for (int x = 0; x < dst.width; ++x) {
        // 2x2 box (clamped at odd edges), per 8-bit channel with rounding.
        uint32_t sum[4] = {0, 0, 0, 0};
        for (int dy = 0; dy < 2; ++dy) {
          for (int dx = 0; dx < 2; ++dx) {
            const int sx = std::min(src.width - 1, 2 * x + dx);
            const int sy = std::min(src.height - 1, 2 * y + dy);
            const uint32_t t = src.texels[size_t(sy) * src.width + sx];
            for (int c = 0; c < 4; ++c) sum[c] += (t >> (8 * c)) & 0xFFu;
          }
        }
        uint32_t packed = 0;
        for (int c = 0; c < 4; ++c) packed |= ((sum[c] + 2) / 4) << (8 * c);
        dst.texels[size_t(y) * dst.width + x] = packed;
      }
    }
    levels.push_back(std::move(dst));
  }
}

void Scene::Append(Scene&& other, const matrix4& world) {
  const int meshBase = int(meshes.size()), materialBase = int(materials.size());
  const int textureBase = int(textures.size());
  auto shift = [](int index, int base) { return index < 0 ? index : index + base; };
  for (Material& m : other.materials) {
    m.diffuseTexture = shift(m.diffuseTexture, textureBase);
    m.lightmap = shift(m.lightmap, textureBase);
    materials.push_back(std::move(m));
  }
  for (Mesh& m : other.meshes) {
    for (MeshRange& r : m.ranges) r.material = shift(r.material, materialBase);
    meshes.push_back(std::move(m));
  }
  for (Texture& t : other.textures) textures.push_back(std::move(t));
  for (Instance& i : other.instances)
    instances.push_back({shift(i.mesh, meshBase), i.world * world});
  for (Light l : other.lights) {
    l.position = l.position * world;
    l.direction = TransformVector(l.direction, world).Normalized();
    lights.push_back(l);
  }
  for (Camera c : other.cameras) {
    c.eye = c.eye * world;
    c.target = c.target * world;
    c.up = TransformVector(c.up, world).Normalized();
    cameras.push_back(c);
  }
  for (Entity& e : other.entities) entities.push_back(std::move(e));
}

size_t Scene::VertexCount() const {
  size_t n = 0;
  for (const Mesh& m : meshes) n += m.positions.size();
  return n;
}

size_t Scene::TriangleCount() const {
  size_t n = 0;
  for (const Instance& i : instances)
    if (i.mesh >= 0 && size_t(i.mesh) < meshes.size()) n += meshes[size_t(i.mesh)].TriangleCount();
  return n;
}

std::vector<triangle3> Scene::WorldTriangles() const {
  std::vector<triangle3> out;
  out.reserve(TriangleCount());
  for (const Instance& inst : instances) {
    if (inst.mesh < 0 || size_t(inst.mesh) >= meshes.size()) continue;
    const Mesh& m = meshes[size_t(inst.mesh)];
    for (size_t t = 0; t + 2 < m.indices.size(); t += 3)
      out.emplace_back(m.positions[m.indices[t]] * inst.world,
                       m.positions[m.indices[t + 1]] * inst.world,
                       m.positions[m.indices[t + 2]] * inst.world);
  }
  return out;
}

aabb3 Scene::Bounds() const {
  aabb3 b;
  for (const Instance& i : instances)
    if (i.mesh >= 0 && size_t(i.mesh) < meshes.size())
      b.Expand(Transform(meshes[size_t(i.mesh)].Bounds(), i.world));
  return b;
}

}  // namespace gimbal
