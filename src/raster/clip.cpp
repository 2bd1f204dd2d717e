// Stage 2, the rare path: triangles that cross the near or far plane or the guard band, clipped
// in clip space (Sutherland-Hodgman) and emitted as a fan.
#include "pipeline.hpp"

namespace gimbal {

template <class Model>
void Renderer::Impl::ClipAndEmit(Chunk& chunk, int32_t material,
                                 const std::array<ClipVertex, 3>& tri,
                                 const typename Model::Face& face, const RenderOptions& options) {
  // Sutherland-Hodgman against near (z >= 0), far (z <= w) and the guard band's four sides.
  std::array<ClipVertex, 12> bufA, bufB;
  ClipVertex* in = bufA.data();
  ClipVertex* out = bufB.data();
  int count = 3;
  for (int k = 0; k < 3; ++k) in[k] = tri[size_t(k)];
  const float g = guard;
  auto distance = [g](int plane, const point4& c) {
    switch (plane) {
      case 0:
        return c.z;
      case 1:
        return c.w - c.z;
      case 2:
        return g * c.w + c.x;
      case 3:
        return g * c.w - c.x;
      case 4:
        return g * c.w + c.y;
      default:
        return g * c.w - c.y;
    }
  };
  for (int plane = 0; plane < 6 && count >= 3; ++plane) {
    bool anyOut = false;
    for (int k = 0; k < count; ++k) anyOut |= distance(plane, in[k].clip) < 0.0f;
    if (!anyOut) continue;
    int n = 0;
    for (int k = 0; k < count; ++k) {
      const ClipVertex& a = in[k];
      const ClipVertex& b = in[(k + 1) % count];
      const float da = distance(plane, a.clip), db = distance(plane, b.clip);
      if (da >= 0.0f) out[n++] = a;
      if ((da >= 0.0f) != (db >= 0.0f)) {
        const float t = da / (da - db);
        ClipVertex& c = out[n++];
        c.clip = point4(a.clip.x + (b.clip.x - a.clip.x) * t, a.clip.y + (b.clip.y - a.clip.y) * t,
                        a.clip.z + (b.clip.z - a.clip.z) * t, a.clip.w + (b.clip.w - a.clip.w) * t);
        c.v = Lerp(a.v, b.v, t);
      }
    }
    std::swap(in, out);
    count = n;
  }
  if (count < 3) {
    ++chunk.culled;
    return;
  }
  ++chunk.clippedTriangles;
  const auto base = static_cast<uint32_t>(chunk.clipped.size());
  for (int k = 0; k < count; ++k) chunk.clipped.push_back(in[k].v);
  for (int k = 1; k + 1 < count; ++k) {
    const std::array<ScreenVertex, 3> sv = {Project(in[0].clip, halfW, halfH),
                                            Project(in[k].clip, halfW, halfH),
                                            Project(in[k + 1].clip, halfW, halfH)};
    const int64_t area = ScreenArea(sv[0], sv[1], sv[2]);
    const CullMode cull = materials[size_t(material)].twoSided ? CullMode::None : options.cull;
    if (!sv[0].ok || !sv[1].ok || !sv[2].ok || CulledArea(area, cull)) {
      ++chunk.culled;
      continue;
    }
    Emit<Model>(chunk, material, sv, area,
                {base | kClippedVertex, (base + uint32_t(k)) | kClippedVertex,
                 (base + uint32_t(k) + 1) | kClippedVertex},
                face, options);
  }
}

#define GIMBAL_INSTANTIATE(M)                                                                     \
  template void Renderer::Impl::ClipAndEmit<M>(Chunk&, int32_t, const std::array<ClipVertex, 3>&, \
                                               const M::Face&, const RenderOptions&);
GIMBAL_FOR_EACH_MODEL(GIMBAL_INSTANTIATE)
#undef GIMBAL_INSTANTIATE

}  // namespace gimbal
