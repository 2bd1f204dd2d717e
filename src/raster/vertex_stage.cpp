// Stage 1: every vertex to view space and clip space (the math core's batch kernels), lit for
// the models that light vertices (Model::LightVertex).
#include "gimbal/math/batch.hpp"
#include "pipeline.hpp"

namespace gimbal {

template <class Model>
void Renderer::Impl::VertexStage(const RenderOptions& options) {
  pool.Run(static_cast<int>(vertexTasks.size()), [&](int task, int worker) {
    const VertexTask& t = vertexTasks[size_t(task)];
    const InstanceWork& w = instances[t.instance];
    const Mesh& mesh = *w.mesh;
    const size_t n = t.end - t.begin;
    const std::span<const point3> positions(mesh.positions.data() + t.begin, n);
    WorkerScratch& s = scratch[size_t(worker)];
    TransformPoints(positions, std::span<point3>(s.a.data(), n), w.toView);
    const bool hasNormals = mesh.normals.size() == mesh.positions.size();
    if (hasNormals)
      TransformNormals(std::span<const point3>(mesh.normals.data() + t.begin, n),
                       std::span<point3>(s.b.data(), n), w.normalMatrix);
    const bool hasUv0 = mesh.uv0.size() == mesh.positions.size();
    const bool hasUv1 = mesh.uv1.size() == mesh.positions.size();
    const bool hasColors = mesh.colors.size() == mesh.positions.size();
    // In place: a Varying returned and then copied would be read back 16 bytes at a time from
    // its fields' smaller stores before they retire.
    auto vertex = [&](Varying& v, size_t i, size_t src) {
      v.position = s.a[i];
      v.normal = hasNormals ? s.b[i] : point3();
      v.uv0 = hasUv0 ? mesh.uv0[src] : uv2{};
      v.uv1 = hasUv1 ? mesh.uv1[src] : uv2{};
      v.diffuse = hasColors ? mesh.colors[src] : color4::White;
      v.specular = color3();
      if constexpr (Model::kLitVertices) {
        const int32_t m =
            w.soleMaterial != kMixed ? w.soleMaterial : vertexMaterial[w.vertexBase + src];
        if (m < 0) return;
        Model::LightVertex(rig, materials[size_t(m)], options.textures, hasColors, v);
      }
    };
    Varying* out = varyings.data() + w.vertexBase + t.begin;
    if (streaming && Model::kLitVertices) {
      // Staged a block at a time, so that they are not streamed before their stores retire.
      constexpr size_t kBlock = 64;
      std::array<Varying, kBlock> block;
      for (size_t i = 0; i < n; i += kBlock) {
        const size_t m = std::min(kBlock, n - i);
        for (size_t k = 0; k < m; ++k) vertex(block[k], i + k, t.begin + i + k);
        StreamCopy(out + i, block.data(), m * sizeof(Varying));
      }
      _mm_sfence();
    } else {
      for (size_t i = 0; i < n; ++i) vertex(out[i], i, t.begin + i);
    }
  });
}

#define GIMBAL_INSTANTIATE(M) template void Renderer::Impl::VertexStage<M>(const RenderOptions&);
GIMBAL_FOR_EACH_MODEL(GIMBAL_INSTANTIATE)
#undef GIMBAL_INSTANTIATE

}  // namespace gimbal
