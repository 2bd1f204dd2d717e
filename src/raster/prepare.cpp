// The frame: materials, instances and their vertex tasks, setup chunks, per-frame state.
#include "pipeline.hpp"

#include <cmath>

namespace gimbal {

namespace {

// The material index a chunk uses for a mesh range: the default material sits after the
// scene's, and a mesh with vertex colours uses the copies after those (vertexColors), whose
// FrameMaterial::vertexDiffuse is set.
int32_t MaterialSlot(int material, size_t sceneMaterials, bool vertexColors) {
  const size_t slot =
      material >= 0 && size_t(material) < sceneMaterials ? size_t(material) : sceneMaterials;
  return static_cast<int32_t>(vertexColors ? slot + sceneMaterials + 1 : slot);
}

}  // namespace

void Renderer::Impl::Prepare(const Scene& scene, const View& view, std::span<const Light> lights,
                             const color4& ambient, const RenderOptions& options,
                             bool litVertices) {
  rig.Set(lights, ambient, view.view, options.lighting);

  // Each material twice (MaterialSlot): as it is, then for meshes with vertex colours.
  const size_t slots = scene.materials.size() + 1;
  anySky = false;
  clipToWorld = matrix4::InverseGeneral(view.view * view.projection).value_or(matrix4::Identity);
  materials.resize(2 * slots);
  for (size_t i = 0; i < slots; ++i) {
    static const Material kDefault;
    const Material& m = i < scene.materials.size() ? scene.materials[i] : kDefault;
    FrameMaterial& f = materials[i];
    f.colors = {m.ambient, m.diffuse, m.specular, m.emissive, m.power};
    auto texture = [&](int index) -> const Texture* {
      if (index < 0 || size_t(index) >= scene.textures.size()) return nullptr;
      const Texture& t = scene.textures[size_t(index)];
      return t.levels.empty() || t.Width() <= 0 || t.Height() <= 0 ? nullptr : &t;
    };
    f.texture = texture(m.diffuseTexture);
    f.lightmap = texture(m.lightmap);
    f.vertexDiffuse = false;  // set in the copy for meshes with vertex colours
    f.alphaTest = m.alphaTest && f.texture != nullptr && options.textures;
    f.plain = !options.textures || (f.texture == nullptr && f.lightmap == nullptr);
    f.emissiveBytes = Image::PackRgba8(color4(m.emissive.r, m.emissive.g, m.emissive.b, 0.0f));
    f.blend = m.blend;
    f.twoSided = m.twoSided;
    f.skyCube = m.sky && options.textures && options.shading <= Shading::Phong;
    for (int k = 0; k < 6; ++k) {
      f.skyFaces[k] = texture(m.skyFaces[size_t(k)]);
      f.skyCube = f.skyCube && f.skyFaces[k] != nullptr;
    }
    anySky = anySky || f.skyCube;
    materials[slots + i] = f;
    materials[slots + i].vertexDiffuse = true;
  }

  // Instances, their vertex ranges in the frame arrays, and the setup chunks.
  const matrix4 viewProjection = view.view * view.projection;
  instances.clear();
  blended.clear();
  vertexTasks.clear();
  chunkCount = 0;
  uint32_t vertexCount = 0;
  for (const Instance& inst : scene.instances) {
    if (inst.mesh < 0 || size_t(inst.mesh) >= scene.meshes.size()) continue;
    const Mesh& mesh = scene.meshes[size_t(inst.mesh)];
    if (mesh.positions.empty() || mesh.indices.size() < 3) continue;
    InstanceWork w;
    w.mesh = &mesh;
    w.toView = inst.world * view.view;
    w.toClip = inst.world * viewProjection;
    w.normalMatrix = matrix4::NormalMatrix(w.toView);
    w.vertexBase = vertexCount;
    const auto id = static_cast<uint32_t>(instances.size());
    instances.push_back(w);
    const auto n = static_cast<uint32_t>(mesh.positions.size());
    // Tasks of a fixed size, whatever the thread count, and whole SIMD batches: the batch
    // kernels' tails round differently (fused multiply-adds in their bodies), so each vertex
    // keeps its place in its batch.
    static_assert(kVertexChunk % 64 == 0);
    for (uint32_t b = 0; b < n; b += kVertexChunk)
      vertexTasks.push_back({id, b, std::min(n, b + kVertexChunk)});
    vertexCount += n;

    const size_t firstChunk = chunkCount;
    const bool vertexColors = mesh.colors.size() == mesh.positions.size();
    auto addChunks = [&](uint32_t firstTri, uint32_t triCount, int material) {
      const int32_t slot = MaterialSlot(material, scene.materials.size(), vertexColors);
      int32_t& sole = instances.back().soleMaterial;
      sole = sole == kNoMaterial || sole == slot ? slot : kMixed;
      while (triCount > 0) {
        if (chunkCount == firstChunk || chunks[chunkCount - 1].count == kTriangleChunk) {
          if (chunkCount == chunks.size()) chunks.emplace_back();
          Chunk& c = chunks[chunkCount++];
          c.instance = id;
          c.count = 0;
          c.segments.clear();
        }
        Chunk& c = chunks[chunkCount - 1];
        const uint32_t take = std::min(triCount, kTriangleChunk - c.count);
        c.segments.push_back({firstTri, take, slot});
        c.count += take;
        firstTri += take;
        triCount -= take;
      }
    };
    const auto triangles = static_cast<uint32_t>(mesh.indices.size() / 3);
    if (mesh.ranges.empty()) {
      addChunks(0, triangles, -1);
    } else {
      for (const MeshRange& r : mesh.ranges) {
        const uint32_t first = r.firstIndex / 3;
        if (first >= triangles) continue;
        const uint32_t count = std::min(r.indexCount / 3, triangles - first);
        const bool known = r.material >= 0 && size_t(r.material) < scene.materials.size();
        const Material* m = known ? &scene.materials[size_t(r.material)] : nullptr;
        if (m != nullptr && m->nodraw) continue;  // Material::nodraw: never drawn
        if (m != nullptr && m->blend != BlendMode::Opaque) {
          // Drawn after every opaque triangle (the blended chunks below); its material still
          // counts for the instance's vertex lighting.
          const int32_t slot = MaterialSlot(r.material, scene.materials.size(), vertexColors);
          int32_t& sole = instances.back().soleMaterial;
          sole = sole == kNoMaterial || sole == slot ? slot : kMixed;
          for (uint32_t t = first; t < first + count; ++t) blended.push_back({id, t, slot, 0.0f});
          continue;
        }
        addChunks(first, count, r.material);
      }
    }
  }
  opaqueChunks = chunkCount;
  AddBlendedChunks();
  varyings.resize(vertexCount);
  halfW = 0.5f * float(options.width);
  halfH = 0.5f * float(options.height);

  // Per-vertex materials for the vertex stage's lighting (the last range naming a vertex wins),
  // for the instances of more than one: the others' vertices all have their sole material.
  const bool mixed = std::any_of(instances.begin(), instances.end(),
                                 [](const InstanceWork& w) { return w.soleMaterial == kMixed; });
  if (litVertices && mixed) {
    vertexMaterial.assign(vertexCount, -1);
    for (size_t c = 0; c < chunkCount; ++c) {
      const Chunk& chunk = chunks[c];
      const InstanceWork& w = instances[chunk.instance];
      if (w.soleMaterial != kMixed) continue;
      const auto& idx = w.mesh->indices;
      const size_t n = w.mesh->positions.size();
      for (const Segment& g : chunk.segments)
        for (size_t i = size_t(g.first) * 3; i < (size_t(g.first) + g.count) * 3; ++i)
          if (idx[i] < n) vertexMaterial[w.vertexBase + idx[i]] = g.material;
    }
  }

  env.rig = &rig;
  env.materials = materials.data();
  env.textures = options.textures;
  env.zNear = view.zNear > 0.0f ? view.zNear : 1e-3f;
  env.zFar = view.zFar > env.zNear ? view.zFar : env.zNear * 2.0f;

  tilesX = (options.width + kTileSize - 1) / kTileSize;
  tilesY = (options.height + kTileSize - 1) / kTileSize;
  for (size_t c = 0; c < chunkCount; ++c) {
    Chunk& chunk = chunks[c];
    chunk.triCount = 0;
    chunk.clipped.clear();
    chunk.fixups.clear();
    chunk.clippedTriangles = chunk.culled = 0;
  }
  for (WorkerScratch& w : scratch) w.shaded = 0;
  clearColor.fill(Image::PackRgba8(options.background));
  clearDepth.fill(1.0f);
  guard = kGuardPixels / (0.5f * float(std::max(options.width, options.height))) - 1.0f;
}

// The blended triangles far to near (the painter's order among themselves: each is blended over
// what lies behind it), by the view-space depth of their centroids, ties in submission order;
// then as chunks after the opaque ones, a chunk per run of one instance, a segment per run of
// consecutive triangles of one material.
void Renderer::Impl::AddBlendedChunks() {
  for (BlendedTriangle& b : blended) {
    const InstanceWork& w = instances[b.instance];
    const Mesh& mesh = *w.mesh;
    const uint32_t* idx = mesh.indices.data() + size_t(b.triangle) * 3;
    point3 sum;
    for (int k = 0; k < 3; ++k)
      if (idx[k] < mesh.positions.size()) sum += mesh.positions[idx[k]];
    b.depth = (point4(sum * (1.0f / 3.0f), 1.0f) * w.toView).z;
    if (!std::isfinite(b.depth)) b.depth = 0.0f;
  }
  std::stable_sort(
      blended.begin(), blended.end(),
      [](const BlendedTriangle& a, const BlendedTriangle& b) { return a.depth > b.depth; });
  for (size_t i = 0; i < blended.size(); ++i) {
    const BlendedTriangle& b = blended[i];
    const bool fresh = chunkCount == opaqueChunks ||
                       chunks[chunkCount - 1].instance != b.instance ||
                       chunks[chunkCount - 1].count == kTriangleChunk;
    if (fresh) {
      if (chunkCount == chunks.size()) chunks.emplace_back();
      Chunk& c = chunks[chunkCount++];
      c.instance = b.instance;
      c.count = 0;
      c.segments.clear();
    }
    Chunk& c = chunks[chunkCount - 1];
    Segment* last = c.segments.empty() ? nullptr : &c.segments.back();
    if (last != nullptr && last->material == b.material &&
        last->first + last->count == b.triangle) {
      ++last->count;
    } else {
      c.segments.push_back({b.triangle, 1, b.material});
    }
    ++c.count;
  }
}

}  // namespace gimbal
