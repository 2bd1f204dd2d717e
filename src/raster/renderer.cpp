#include "gimbal/raster/renderer.hpp"

#include <chrono>

#include "coverage.hpp"
#include "gimbal/core/check.hpp"
#include "pipeline.hpp"

namespace gimbal {

namespace {

// The frame state for `options`, with its threads (0: the available cores).
std::unique_ptr<Renderer::Impl> MakeImpl(const RenderOptions& options) {
  GIMBAL_CHECK(options.width > 0 && options.height > 0 && options.width <= kMaxSide &&
               options.height <= kMaxSide);
  return std::make_unique<Renderer::Impl>(options.threads > 0 ? options.threads : AvailableCores());
}

}  // namespace

Renderer::Renderer(const RenderOptions& options) : options_(options), impl_(MakeImpl(options)) {}

Renderer::~Renderer() = default;

int Renderer::ThreadCount() const { return impl_->pool.Size(); }

void Renderer::Render(const Scene& scene, const View& view, Image& out, ImageF* depth,
                      RenderStats* stats) {
  Render(scene, view, scene.lights, scene.ambient, out, depth, stats);
}

void Renderer::Render(const Scene& scene, const View& view, std::span<const Light> lights,
                      const color4& ambient, Image& out, ImageF* depth, RenderStats* stats) {
  Impl& im = *impl_;
  const RenderOptions& o = options_;
  if (out.width != o.width || out.height != o.height) out = Image(o.width, o.height);
  if (depth != nullptr &&
      (depth->width != o.width || depth->height != o.height || depth->channels != 1))
    *depth = ImageF(o.width, o.height, 1, 1.0f);
  im.streaming = im.chooser.Next();
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const SimdLevel level = std::min(o.simd.value_or(ActiveSimdLevel()), DetectSimdLevel());
  Clock::time_point t1, t2;
  detail::WithModel(o.shading, [&](auto model) {
    using Model = decltype(model);
    im.Prepare(scene, view, lights, ambient, o, Model::kLitVertices);
    im.VertexStage<Model>(o);
    t1 = Clock::now();
    im.SetupStage<Model>(o, level);
    t2 = Clock::now();
    im.TileStage<Model>(o, level, out, depth);
  });
  const auto t3 = Clock::now();
  im.chooser.Record(std::chrono::duration<double, std::milli>(t3 - t0).count());
  if (stats != nullptr) {
    *stats = RenderStats{};
    auto ms = [](auto a, auto b) {
      return std::chrono::duration<double, std::milli>(b - a).count();
    };
    stats->vertexMs = ms(t0, t1);
    stats->setupMs = ms(t1, t2);
    stats->tileMs = ms(t2, t3);
    stats->streamingStores = im.streaming;
    for (const auto& w : im.instances) stats->trianglesIn += w.mesh->indices.size() / 3;
    for (size_t c = 0; c < im.chunkCount; ++c) {
      stats->trianglesClipped += im.chunks[c].clippedTriangles;
      stats->trianglesCulled += im.chunks[c].culled;
      stats->trianglesDrawn += im.chunks[c].triCount;
    }
    for (const auto& w : im.scratch) stats->pixelsShaded += w.shaded;
  }
}

std::vector<uint16_t> detail::CountCoverage(const RenderOptions& options, const Scene& scene,
                                            const View& view) {
  const std::unique_ptr<Renderer::Impl> impl = MakeImpl(options);
  Renderer::Impl& im = *impl;
  std::vector<uint16_t> counts(size_t(options.width) * size_t(options.height), 0);
  detail::WithModel(options.shading, [&](auto model) {
    using Model = decltype(model);
    im.Prepare(scene, view, scene.lights, scene.ambient, options, Model::kLitVertices);
    im.VertexStage<Model>(options);
    im.SetupStage<Model>(options,
                         std::min(options.simd.value_or(ActiveSimdLevel()), DetectSimdLevel()));
    im.coverage = &counts;
    im.pool.Run(im.tilesX * im.tilesY, [&](int tile, int worker) {
      im.RasterTile<Model>(tile, worker, options, SimdLevel::Scalar);
    });
  });
  return counts;
}

}  // namespace gimbal
