// Stage 2: each chunk's triangles projected, culled, set up in fixed point (eight at a time with
// AVX2) and binned into the tiles they touch, with the shading model's per-triangle records.
#include "pipeline.hpp"

namespace gimbal {

template <class Model>
void Renderer::Impl::Emit(Chunk& chunk, int32_t material, const std::array<ScreenVertex, 3>& sv,
                          int64_t area, const std::array<uint32_t, 3>& index,
                          const typename Model::Face& face, const RenderOptions& options) {
  const Clockwise c(sv, area, index);
  TriSetup g;
  if (!detail::SetupGeometry(c.X, c.Y, c.z, options.width, options.height, g)) {
    ++chunk.culled;
    return;
  }
  Place<Model>(chunk, material, g, c, face, options);
}

template <class Model>
void Renderer::Impl::Place(Chunk& chunk, int32_t material, const TriSetup& geometry,
                           const Clockwise& c, const typename Model::Face& face,
                           const RenderOptions& options) {
  const uint32_t local = chunk.triCount++;
  if (local == chunk.tris.size()) chunk.tris.emplace_back();
  TriSetup t = geometry;
  const uint32_t* vertex = c.vertex;
  t.invW[0] = c.invW[0];
  t.invW[1] = c.invW[1];
  t.invW[2] = c.invW[2];
  // All three vertices are in varyings, or all three in chunk.clipped (which may still grow: a
  // pointer once the chunk is done).
  const uint32_t i0 = vertex[0] & ~kClippedVertex;
  for (int k = 1; k < 3; ++k)
    t.dv[k - 1] = static_cast<int32_t>(int64_t(vertex[k] & ~kClippedVertex) - i0);
  if ((vertex[0] & kClippedVertex) == 0) {
    t.v0 = &varyings[i0];
  } else {
    t.v0 = nullptr;
    chunk.fixups.push_back({local, i0});
  }
  if (!options.depthTest) t.z0 = t.zA = t.zB = 0.0f;  // RenderOptions::depthTest
  t.material = material;
  t.opaque = t.noSpecular = false;
  if constexpr (detail::kHasRecord<Model>) {  // before t is stored: the record may set its flags
    auto& records = chunk.Records<Model>();
    if (local == records.size()) records.emplace_back();
    const Varying* v[3];
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = vertex[k] & ~kClippedVertex;
      v[k] = (vertex[k] & kClippedVertex) != 0 ? &chunk.clipped[i] : &varyings[i];
    }
    Model::MakeRecord(t, v, face, materials[size_t(material)], options.textures, streaming,
                      records[local]);
  }
  if (streaming) {
    StreamStore(&chunk.tris[local], t);
  } else {
    chunk.tris[local] = t;
  }
  for (int ty = t.minY >> kTileShift; ty <= (t.maxY >> kTileShift); ++ty)
    for (int tx = t.minX >> kTileShift; tx <= (t.maxX >> kTileShift); ++tx)
      chunk.pairs.push_back((uint64_t(ty) * uint64_t(tilesX) + uint64_t(tx)) << 32 | local);
}

void Renderer::Impl::ListVertices(Chunk& chunk, const Mesh& mesh, WorkerScratch& s) {
  const size_t n = mesh.positions.size();
  bool same = chunk.sourceVertexCount == n && chunk.source.size() == size_t(chunk.count) * 3;
  for (size_t at = 0, g = 0; same && g < chunk.segments.size(); ++g) {
    const Segment& segment = chunk.segments[g];
    const auto first = mesh.indices.begin() + ptrdiff_t(segment.first) * 3;
    same = std::equal(first, first + ptrdiff_t(segment.count) * 3,
                      chunk.source.begin() + ptrdiff_t(at));
    at += size_t(segment.count) * 3;
  }
  if (same) return;
  chunk.source.clear();
  for (const Segment& segment : chunk.segments) {
    const auto first = mesh.indices.begin() + ptrdiff_t(segment.first) * 3;
    chunk.source.insert(chunk.source.end(), first, first + ptrdiff_t(segment.count) * 3);
  }
  chunk.sourceVertexCount = n;
  if (s.slotOf.size() < n) s.slotOf.resize(n, kNoSlot);
  chunk.vertices.clear();
  chunk.slots.resize(chunk.source.size());
  for (size_t i = 0; i < chunk.source.size(); ++i) {
    const uint32_t v = chunk.source[i];
    if (v >= n) {
      chunk.slots[i] = kNoSlot;
      continue;
    }
    if (s.slotOf[v] == kNoSlot) {
      s.slotOf[v] = static_cast<uint16_t>(chunk.vertices.size());
      chunk.vertices.push_back(v);
    }
    chunk.slots[i] = s.slotOf[v];
  }
  for (const uint32_t v : chunk.vertices) s.slotOf[v] = kNoSlot;  // clean for the next use
}

template <class Model>
void Renderer::Impl::SetupChunk(Chunk& chunk, const RenderOptions& options, int worker,
                                SimdLevel level) {
  const InstanceWork& w = instances[chunk.instance];
  const Mesh& mesh = *w.mesh;
  WorkerScratch& s = scratch[size_t(worker)];
  ListVertices(chunk, mesh, s);
  chunk.pairs.clear();
  // One vertex's clip coordinates are the same in every chunk that uses it (scalar, not a batch
  // kernel whose results could depend on a point's place in the batch): shared edges must meet.
  for (size_t i = 0; i < chunk.vertices.size(); ++i) {
    const point4 c = point4(mesh.positions[chunk.vertices[i]], 1.0f) * w.toClip;
    s.clip[i] = c;
    s.screen[i] = Project(c, halfW, halfH);
    s.outcode[i] = static_cast<uint8_t>(Classify(c, guard));
  }
  const ScreenVertex* screen = s.screen.data();
  const point4* clip = s.clip.data();
  const bool vertexColours = mesh.colors.size() == mesh.positions.size();
  // Triangles inside the guard band wait in `batch` for SetupGeometryAvx2, eight at a time, in
  // their order: a triangle to clip first takes the ones before it through.
  const bool batched = level >= SimdLevel::AVX2;
  detail::Geometry8 batch;
  struct Waiting {
    Clockwise c;
    int32_t material;
    typename Model::Face face;
  };
  std::array<Waiting, 8> waiting;
  int waitingCount = 0;
  auto flush = [&] {
    if (waitingCount == 0) return;
    for (int k = waitingCount; k < 8; ++k)  // spare lanes repeat the first
      for (int v = 0; v < 3; ++v) {
        batch.X[v][k] = batch.X[v][0];
        batch.Y[v][k] = batch.Y[v][0];
        batch.z[v][k] = batch.z[v][0];
      }
    std::array<TriSetup, 8> out;
    const int live = detail::SetupGeometryAvx2(batch, options.width, options.height, out.data());
    for (int k = 0; k < waitingCount; ++k) {
      const Waiting& w8 = waiting[size_t(k)];
      if ((live & (1 << k)) != 0) {
        Place<Model>(chunk, w8.material, out[size_t(k)], w8.c, w8.face, options);
      } else {
        ++chunk.culled;
      }
    }
    waitingCount = 0;
  };
  const uint16_t* slot = chunk.slots.data();
  const uint8_t* outcode = s.outcode.data();
  for (const Segment& segment : chunk.segments) {
    const int32_t material = segment.material;
    const FrameMaterial& fm = materials[size_t(material)];
    const bool readsVertices = Model::ReadsVertices(fm, options.textures);
    const CullMode cull = fm.twoSided ? CullMode::None : options.cull;
    for (uint32_t t = segment.first; t < segment.first + segment.count; ++t, slot += 3) {
      if (slot[0] == kNoSlot || slot[1] == kNoSlot || slot[2] == kNoSlot) {
        ++chunk.culled;
        continue;
      }
      const ScreenVertex &s0 = screen[slot[0]], &s1 = screen[slot[1]], &s2 = screen[slot[2]];
      // Where all three vertices project (w > 0, near the screen), the winding on screen is
      // the true one, whatever clipping the triangle still needs: culled here already.
      const int64_t area = ScreenArea(s0, s1, s2);
      if (s0.ok && s1.ok && s2.ok && CulledArea(area, cull)) {
        ++chunk.culled;
        continue;
      }
      const uint32_t* idx = mesh.indices.data() + size_t(t) * 3;
      const std::array<uint32_t, 3> index = {w.vertexBase + idx[0], w.vertexBase + idx[1],
                                             w.vertexBase + idx[2]};
      const int k0 = outcode[slot[0]], k1 = outcode[slot[1]], k2 = outcode[slot[2]];
      // Not finite, or outside one of the frustum's planes entirely: nothing to draw.
      if (((k0 | k1 | k2) & kNotFinite) != 0 || (k0 & k1 & k2 & kOutside) != 0) {
        ++chunk.culled;
        continue;
      }
      const typename Model::Face face = Model::MakeFace(rig, fm, vertexColours, varyings[index[0]],
                                                        varyings[index[1]], varyings[index[2]]);
      if (((k0 | k1 | k2) & kNeedsClip) == 0) {
        // Inside the guard band (kNeedsClip clear): all three project.
        if (!batched) {
          Emit<Model>(chunk, material, {s0, s1, s2}, area, index, face, options);
          continue;
        }
        const Clockwise c({s0, s1, s2}, area, index);
        const auto k = size_t(waitingCount);
        for (int v = 0; v < 3; ++v) {
          batch.X[v][k] = c.X[v];
          batch.Y[v][k] = c.Y[v];
          batch.z[v][k] = c.z[v];
        }
        waiting[k] = Waiting{c, material, face};
        // The model's record reads the vertices (Gouraud's planes, their lit colours), which the
        // vertex stage wrote on any core: fetched while the batch fills.
        if (readsVertices)
          for (int v = 0; v < 3; ++v) {
            const char* at = reinterpret_cast<const char*>(&varyings[index[size_t(v)]]);
            __builtin_prefetch(at + offsetof(Varying, diffuse));
            __builtin_prefetch(at + sizeof(Varying) - 1);
          }
        if (++waitingCount == 8) flush();
      } else {
        flush();
        ClipAndEmit<Model>(chunk, material,
                           {ClipVertex{clip[slot[0]], varyings[index[0]]},
                            ClipVertex{clip[slot[1]], varyings[index[1]]},
                            ClipVertex{clip[slot[2]], varyings[index[2]]}},
                           face, options);
      }
    }
  }
  flush();
  // Group the pairs by tile (a counting sort, stable).
  std::vector<uint32_t>& start = chunk.binStart;
  start.assign(size_t(tilesX) * size_t(tilesY) + 1, 0);
  for (const uint64_t pair : chunk.pairs) ++start[size_t(pair >> 32) + 1];
  for (size_t t = 1; t < start.size(); ++t) start[t] += start[t - 1];
  chunk.binned.resize(chunk.pairs.size());
  for (const uint64_t pair : chunk.pairs)
    chunk.binned[start[size_t(pair >> 32)]++] = uint32_t(pair);
  for (size_t t = start.size() - 1; t > 0; --t) start[t] = start[t - 1];  // back to the starts
  start[0] = 0;
  if (streaming) _mm_sfence();
  // The chunk's arrays no longer grow: clipped vertices get their pointers.
  for (const Chunk::Fixup& f : chunk.fixups) chunk.tris[f.triangle].v0 = &chunk.clipped[f.vertex];
}

template <class Model>
void Renderer::Impl::SetupStage(const RenderOptions& options, SimdLevel level) {
  pool.Run(static_cast<int>(chunkCount), [&](int task, int worker) {
    SetupChunk<Model>(chunks[size_t(task)], options, worker, level);
  });
}

#define GIMBAL_INSTANTIATE(M)                                                                    \
  template void Renderer::Impl::SetupStage<M>(const RenderOptions&, SimdLevel);                  \
  template void Renderer::Impl::Emit<M>(Chunk&, int32_t, const std::array<ScreenVertex, 3>&,     \
                                        int64_t, const std::array<uint32_t, 3>&, const M::Face&, \
                                        const RenderOptions&);
GIMBAL_FOR_EACH_MODEL(GIMBAL_INSTANTIATE)
#undef GIMBAL_INSTANTIATE

}  // namespace gimbal
