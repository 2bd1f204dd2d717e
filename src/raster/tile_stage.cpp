// Stage 3: each tile rasterized (depth and the visibility buffer) and shaded by the frame's
// shading model, with the scalar reference, SSE2 or AVX2 kernels.
#include "gimbal/shade/cube_map.hpp"
#include "pipeline.hpp"
#include "raster_sse2.hpp"
#include "shade_sse2.hpp"

namespace gimbal {

// Always inlined: GCC finds a function that only prefetches free of side effects, and drops a
// call to it that it did not inline (as it did for GouraudModel's, making the bunny's tiles 40 %
// slower).
template <class Model>
__attribute__((always_inline)) inline void Renderer::Impl::PrefetchTriangle(const Chunk& chunk,
                                                                            uint32_t local) {
  const char* tri = reinterpret_cast<const char*>(&chunk.tris[local]);
  static_assert(sizeof(TriSetup) == 128 && alignof(TriSetup) == 64);
  __builtin_prefetch(tri);
  __builtin_prefetch(tri + 64);
  if constexpr (Model::kPrefetchRecord) {
    const char* record = reinterpret_cast<const char*>(chunk.RecordOf<Model>(local));
    __builtin_prefetch(record);
    __builtin_prefetch(record + sizeof(typename Model::Record) - 1);
  }
}

template <class Model>
bool Renderer::Impl::RasterTile(int tile, int worker, const RenderOptions& options,
                                SimdLevel level) {
  WorkerScratch& s = scratch[size_t(worker)];
  const int tileX0 = (tile % tilesX) * kTileSize, tileY0 = (tile / tilesX) * kTileSize;
  const int tileX1 = std::min(tileX0 + kTileSize, options.width) - 1;
  const int tileY1 = std::min(tileY0 + kTileSize, options.height) - 1;
  std::memcpy(s.depth.data(), clearDepth.data(), sizeof(clearDepth));
  uint16_t* cover = coverage != nullptr ? coverage->data() : nullptr;
  if (level != SimdLevel::Scalar && cover == nullptr)  // the SIMD shade pass writes over it
    std::memcpy(s.color.data(), clearColor.data(), sizeof(clearColor));
  const bool plainHere = cover == nullptr && DrawsPlainInRaster<Model>(level);
  bool deferred = false;  // a triangle left for the shade pass
  size_t large = 0;       // large triangles through RasterLargeAvx2 so far
  size_t drawn = 0;
  for (size_t c = 0; c < opaqueChunks; ++c) {
    const Chunk& chunk = chunks[c];
    const std::span<const uint32_t> bin = chunk.Bin(tile);
    for (size_t i = 0; i < bin.size(); ++i) {
      const uint32_t local = bin[i];
      // A tile's triangles lie all over the chunk's array (written by the setup stage, out of
      // the caches by now): fetch a few ahead, into the next chunk's bin near the end of this
      // one's (a tile's bins hold about a dozen triangles each).
      if (i + kPrefetch < bin.size()) {
        PrefetchTriangle<Model>(chunk, bin[i + kPrefetch]);
      } else if (c + 1 < opaqueChunks) {
        const std::span<const uint32_t> next = chunks[c + 1].Bin(tile);
        if (i + kPrefetch - bin.size() < next.size())
          PrefetchTriangle<Model>(chunks[c + 1], next[i + kPrefetch - bin.size()]);
      }
      const TriSetup& t = chunk.tris[local];
      const uint32_t id = (uint32_t(c) << 16) | local;
      const int x0 = std::max<int>(t.minX, tileX0), x1 = std::min<int>(t.maxX, tileX1);
      const int y0 = std::max<int>(t.minY, tileY0), y1 = std::min<int>(t.maxY, tileY1);
      const FrameMaterial& material = materials[size_t(t.material)];
      if constexpr (Model::kEightLanes) {
        if (plainHere && material.plain) {
          // Only where an earlier triangle awaits the shade pass do its ids need clearing.
          drawn += detail::DrawPlainAvx2(Model{}, t, x0, x1, y0, y1, tileX0, tileY0, s.depth.data(),
                                         s.color.data(), deferred ? s.id.data() : nullptr,
                                         chunk.RecordOf<Model>(local));
          continue;
        }
      }
      if (!deferred) {  // the ids matter from the first triangle for the shade pass on
        static_assert(kNoTriangle == 0xFFFFFFFFu);
        std::memset(s.id.data(), 0xFF, sizeof(s.id));
        deferred = true;
      }
      if (level >= SimdLevel::AVX2 && cover == nullptr) {
        const FrameMaterial* cut = material.alphaTest ? &material : nullptr;
        if (t.small) {
          detail::RasterSmallAvx2(t, id, x0, x1, y0, y1, tileX0, tileY0, s.depth.data(),
                                  s.id.data(), cut);
        } else {
          detail::RasterLargeAvx2(t, id, x0, x1, y0, y1, tileX0, tileY0, s.depth.data(),
                                  s.id.data(), cut, s.spans[std::min(large++, kTileSpans)]);
        }
        continue;
      }
      if (level >= SimdLevel::SSE2 && cover == nullptr && !material.alphaTest) {
        if (t.small) {
          RasterSmallSse2(t, id, x0, x1, y0, y1, tileX0, tileY0, s.depth.data(), s.id.data());
        } else {
          RasterLargeSse2(t, id, x0, x1, y0, y1, tileX0, tileY0, s.depth.data(), s.id.data());
        }
        continue;
      }
      const int64_t sx0 = int64_t(x0) * kSubPixel + kSubPixel / 2;
      const int64_t step0 = int64_t(t.a[0]) * kSubPixel, step1 = int64_t(t.a[1]) * kSubPixel,
                    step2 = int64_t(t.a[2]) * kSubPixel;
      // Cut-out materials sample their texture's alpha here, before the depth test.
      detail::Fragment cut{};
      const bool alphaTest = material.alphaTest && cover == nullptr;
      if (alphaTest) cut.Begin(t, material);
      for (int y = y0; y <= y1; ++y) {
        const int64_t sy = int64_t(y) * kSubPixel + kSubPixel / 2;
        int64_t e0 = t.a[0] * sx0 + t.b[0] * sy + t.c[0];
        int64_t e1 = t.a[1] * sx0 + t.b[1] * sy + t.c[1];
        int64_t e2 = t.a[2] * sx0 + t.b[2] * sy + t.c[2];
        const float dy = (float(y) + 0.5f) - t.refY;
        const float zRow = t.z0 + t.zB * dy;
        const int row = (y - tileY0) * kTileSize - tileX0;
        for (int x = x0; x <= x1; ++x, e0 += step0, e1 += step1, e2 += step2) {
          if ((e0 | e1 | e2) < 0) continue;
          if (cover != nullptr) {
            ++cover[size_t(y) * size_t(options.width) + size_t(x)];
            continue;
          }
          const float z = std::clamp(zRow + t.zA * ((float(x) + 0.5f) - t.refX), 0.0f, 1.0f);
          float& d = s.depth[size_t(row + x)];
          if (alphaTest && z <= d) {
            cut.At(x, y);
            if (!(cut.Sample(*material.texture, 0).a >= 0.5f)) continue;
          }
          if (z <= d) {
            d = z;
            s.id[size_t(row + x)] = id;
          }
        }
      }
    }
  }
  s.shaded += drawn;
  // A tile of blended triangles only: the scalar shade pass reads the ids all the same.
  if (!deferred && level == SimdLevel::Scalar && cover == nullptr)
    std::memset(s.id.data(), 0xFF, sizeof(s.id));
  return deferred;
}

template <class Model>
void Renderer::Impl::ShadeTile(int tile, int worker, const RenderOptions& options, Image& out,
                               ImageF* depth) {
  WorkerScratch& s = scratch[size_t(worker)];
  const int tileX0 = (tile % tilesX) * kTileSize, tileY0 = (tile / tilesX) * kTileSize;
  const int tileX1 = std::min(tileX0 + kTileSize, options.width);
  const int tileY1 = std::min(tileY0 + kTileSize, options.height);
  const uint32_t background = Image::PackRgba8(options.background);
  uint32_t lastId = kNoTriangle;
  detail::Fragment f{};
  size_t shaded = 0;
  for (int y = tileY0; y < tileY1; ++y) {
    uint32_t* dst = out.pixels.data() + size_t(y) * size_t(options.width);
    const size_t row = size_t(y - tileY0) * kTileSize - size_t(tileX0);
    if (depth != nullptr)
      std::copy(
          s.depth.begin() + ptrdiff_t(row + size_t(tileX0)),
          s.depth.begin() + ptrdiff_t(row + size_t(tileX1)),
          depth->data.begin() + ptrdiff_t(size_t(y) * size_t(options.width) + size_t(tileX0)));
    for (int x = tileX0; x < tileX1; ++x) {
      const uint32_t id = s.id[row + size_t(x)];
      if (id == kNoTriangle) {
        dst[x] = background;
        continue;
      }
      if (id != lastId) {
        lastId = id;
        const Chunk& chunk = chunks[id >> 16];
        const TriSetup& t = chunk.tris[id & 0xFFFFu];
        f.Begin(t, materials[size_t(t.material)]);
        Model::Begin(f, chunk.RecordOf<Model>(id & 0xFFFFu));
      }
      f.At(x, y);
      dst[x] = Image::PackRgba8(Model::Shade(f, env));
      ++shaded;
    }
  }
  s.shaded += shaded;
}

// Triangle by triangle, in the order they were rasterized: every group of four pixels of the
// triangle's box that the visibility buffer gives it is shaded across the lanes into the tile's
// colour buffer, which starts as the background. Each pixel is shaded once, by its owner.
template <class Model>
void Renderer::Impl::ShadeTileSimd(int tile, int worker, const RenderOptions& options,
                                   SimdLevel level, bool deferred, Image& out, ImageF* depth) {
  WorkerScratch& s = scratch[size_t(worker)];
  const int tileX0 = (tile % tilesX) * kTileSize, tileY0 = (tile / tilesX) * kTileSize;
  const int tileX1 = std::min(tileX0 + kTileSize, options.width);
  const int tileY1 = std::min(tileY0 + kTileSize, options.height);
  const bool plainDrawn = DrawsPlainInRaster<Model>(level);
  detail::Fragment4 q;
  size_t shaded = 0;
  size_t large = 0;  // as RasterTile counts them
  for (size_t c = 0; c < (deferred ? opaqueChunks : 0); ++c) {
    const Chunk& chunk = chunks[c];
    const std::span<const uint32_t> bin = chunk.Bin(tile);
    for (size_t b = 0; b < bin.size(); ++b) {
      const uint32_t local = bin[b];
      // The triangles are in the cache from the raster pass, their vertices not (a mesh's
      // vertices are all over its array): fetch those of a triangle a few ahead.
      if (b + kPrefetch < bin.size()) {
        const TriSetup& ahead = chunk.tris[bin[b + kPrefetch]];
        for (int k = 0; k < 3; ++k) {
          const Varying* v = &ahead.V(k);
          __builtin_prefetch(reinterpret_cast<const char*>(v));
          __builtin_prefetch(reinterpret_cast<const char*>(v + 1) - 1);
        }
      }
      const TriSetup& t = chunk.tris[local];
      if (plainDrawn && materials[size_t(t.material)].plain) continue;  // drawn already
      const uint32_t id = (uint32_t(c) << 16) | local;
      const auto* record = chunk.RecordOf<Model>(local);
      const __m128i id4 = _mm_set1_epi32(static_cast<int>(id));
      // Groups of four from a multiple of four in tile coordinates (the buffers are 64 wide).
      const int gx0 = (std::max<int>(t.minX, tileX0) - tileX0) & ~3;
      const int gx1 = std::min<int>(t.maxX, tileX1 - 1) - tileX0;
      const int y0 = std::max<int>(t.minY, tileY0), y1 = std::min<int>(t.maxY, tileY1 - 1);
      const detail::RowSpans* spans = nullptr;
      if (level >= SimdLevel::AVX2 && !t.small) {
        if (large < kTileSpans) spans = &s.spans[large];
        ++large;
      }
      if constexpr (Model::kEightLanes) {
        if (level >= SimdLevel::AVX2) {
          // Small triangles from their box's left edge, as RasterSmallAvx2 groups them.
          const int left = std::max<int>(t.minX, tileX0) - tileX0;
          const int start = t.small ? detail::GroupStart(left, gx1) : left & ~7;
          shaded += detail::ShadeTriangleAvx2(Model{}, t, id, materials[size_t(t.material)], env,
                                              start, gx1, y0, y1, tileX0, tileY0, s.id.data(),
                                              s.color.data(), spans, record);
          continue;
        }
      }
      bool begun = false;
      for (int y = y0; y <= y1; ++y) {
        const size_t row = size_t(y - tileY0) * kTileSize;
        for (int gx = gx0; gx <= gx1; gx += 4) {
          const __m128i ids =
              _mm_load_si128(reinterpret_cast<const __m128i*>(s.id.data() + row + size_t(gx)));
          const __m128i hit = _mm_cmpeq_epi32(ids, id4);
          const int active = _mm_movemask_ps(_mm_castsi128_ps(hit));
          if (active == 0) continue;
          if (!begun) {
            q.f.Begin(t, materials[size_t(t.material)]);
            Model::Begin(q.f, record);
            begun = true;
          }
          q.At(tileX0 + gx, y);
          __m128i packed;
          if constexpr (Model::kFourLanes) {
            packed = Model::Shade4(q, env, active);
          } else {
            alignas(16) uint32_t lanes[4] = {0, 0, 0, 0};
            for (int i = 0; i < 4; ++i)
              if ((active & (1 << i)) != 0)
                lanes[i] = Image::PackRgba8(Model::Shade(q.Lane(i), env));
            packed = _mm_load_si128(reinterpret_cast<const __m128i*>(lanes));
          }
          __m128i* dst = reinterpret_cast<__m128i*>(s.color.data() + row + size_t(gx));
          _mm_store_si128(dst, _mm_or_si128(_mm_and_si128(hit, packed),
                                            _mm_andnot_si128(hit, _mm_load_si128(dst))));
          shaded += size_t(__builtin_popcount(unsigned(active)));
        }
      }
    }
  }
  for (int y = tileY0; y < tileY1; ++y) {
    const size_t row = size_t(y - tileY0) * kTileSize;
    const size_t at = size_t(y) * size_t(options.width) + size_t(tileX0);
    StreamCopy(out.pixels.data() + at, s.color.data() + row, size_t(tileX1 - tileX0) * 4);
    if (depth != nullptr)
      StreamCopy(depth->data.data() + at, s.depth.data() + row, size_t(tileX1 - tileX0) * 4);
  }
  _mm_sfence();
  s.shaded += shaded;
}

template <class Model>
void Renderer::Impl::BlendTile(int tile, int worker, const RenderOptions& options, Image& out) {
  WorkerScratch& s = scratch[size_t(worker)];
  const int tileX0 = (tile % tilesX) * kTileSize, tileY0 = (tile / tilesX) * kTileSize;
  const int tileX1 = std::min(tileX0 + kTileSize, options.width) - 1;
  const int tileY1 = std::min(tileY0 + kTileSize, options.height) - 1;
  detail::Fragment f{};
  size_t shaded = 0;
  for (size_t c = opaqueChunks; c < chunkCount; ++c) {
    const Chunk& chunk = chunks[c];
    for (const uint32_t local : chunk.Bin(tile)) {
      const TriSetup& t = chunk.tris[local];
      const FrameMaterial& material = materials[size_t(t.material)];
      const int x0 = std::max<int>(t.minX, tileX0), x1 = std::min<int>(t.maxX, tileX1);
      const int y0 = std::max<int>(t.minY, tileY0), y1 = std::min<int>(t.maxY, tileY1);
      f.Begin(t, material);
      Model::Begin(f, chunk.RecordOf<Model>(local));
      const bool alphaTest = material.alphaTest;
      const int64_t sx0 = int64_t(x0) * kSubPixel + kSubPixel / 2;
      const int64_t step0 = int64_t(t.a[0]) * kSubPixel, step1 = int64_t(t.a[1]) * kSubPixel,
                    step2 = int64_t(t.a[2]) * kSubPixel;
      for (int y = y0; y <= y1; ++y) {
        const int64_t sy = int64_t(y) * kSubPixel + kSubPixel / 2;
        int64_t e0 = t.a[0] * sx0 + t.b[0] * sy + t.c[0];
        int64_t e1 = t.a[1] * sx0 + t.b[1] * sy + t.c[1];
        int64_t e2 = t.a[2] * sx0 + t.b[2] * sy + t.c[2];
        const float dy = (float(y) + 0.5f) - t.refY;
        const float zRow = t.z0 + t.zB * dy;
        const int row = (y - tileY0) * kTileSize - tileX0;
        uint32_t* dst = out.pixels.data() + size_t(y) * size_t(options.width);
        for (int x = x0; x <= x1; ++x, e0 += step0, e1 += step1, e2 += step2) {
          if ((e0 | e1 | e2) < 0) continue;
          const float z = std::clamp(zRow + t.zA * ((float(x) + 0.5f) - t.refX), 0.0f, 1.0f);
          if (!(z <= s.depth[size_t(row + x)])) continue;  // behind an opaque surface
          f.At(x, y);
          if (alphaTest && !(f.Sample(*material.texture, 0).a >= 0.5f)) continue;
          dst[x] = detail::BlendPixel(material.blend, Model::Shade(f, env), dst[x]);
          ++shaded;
        }
      }
    }
  }
  s.shaded += shaded;
}

void Renderer::Impl::SkyTile(int tile, int worker, const RenderOptions& options, Image& out) {
  const WorkerScratch& s = scratch[size_t(worker)];
  const int tileX0 = (tile % tilesX) * kTileSize, tileY0 = (tile / tilesX) * kTileSize;
  const int tileX1 = std::min(tileX0 + kTileSize, options.width);
  const int tileY1 = std::min(tileY0 + kTileSize, options.height);
  for (int y = tileY0; y < tileY1; ++y) {
    const float ny = 1.0f - (float(y) + 0.5f) / halfH;
    for (int x = tileX0; x < tileX1; ++x) {
      const uint32_t id = s.id[size_t(y - tileY0) * kTileSize + size_t(x - tileX0)];
      if (id == kNoTriangle) continue;
      const TriSetup& t = chunks[id >> 16].tris[id & 0xFFFFu];
      const FrameMaterial& m = materials[size_t(t.material)];
      if (!m.skyCube) continue;
      const float nx = (float(x) + 0.5f) / halfW - 1.0f;
      const point4 a = point4(nx, ny, 0.0f, 1.0f) * clipToWorld;
      const point4 b = point4(nx, ny, 1.0f, 1.0f) * clipToWorld;
      const point3 dir = point3(b.x, b.y, b.z) / b.w - point3(a.x, a.y, a.z) / a.w;
      const CubeTexel c = CubeLookup(dir);
      out.pixels[size_t(y) * size_t(options.width) + size_t(x)] =
          SampleTexel(*m.skyFaces[c.face], c.u, c.v, 0.0f, 0.0f, 0.0f, 0.0f);
    }
  }
}

bool Renderer::Impl::FillEmptyTile(int tile, const RenderOptions& options, Image& out,
                                   ImageF* depth) {
  for (size_t c = 0; c < chunkCount; ++c)
    if (!chunks[c].Bin(tile).empty()) return false;
  const int tileX0 = (tile % tilesX) * kTileSize, tileY0 = (tile / tilesX) * kTileSize;
  const int tileX1 = std::min(tileX0 + kTileSize, options.width);
  const int tileY1 = std::min(tileY0 + kTileSize, options.height);
  const auto w = size_t(tileX1 - tileX0);
  for (int y = tileY0; y < tileY1; ++y) {
    const size_t at = size_t(y) * size_t(options.width) + size_t(tileX0);
    StreamCopy(out.pixels.data() + at, clearColor.data(), w * 4);
    if (depth != nullptr) StreamCopy(depth->data.data() + at, clearDepth.data(), w * 4);
  }
  _mm_sfence();
  return true;
}

template <class Model>
void Renderer::Impl::TileStage(const RenderOptions& options, SimdLevel level, Image& out,
                               ImageF* depth) {
  pool.Run(tilesX * tilesY, [&](int tile, int worker) {
    if (FillEmptyTile(tile, options, out, depth)) return;
    const bool deferred = RasterTile<Model>(tile, worker, options, level);
    if (level == SimdLevel::Scalar) {
      ShadeTile<Model>(tile, worker, options, out, depth);
    } else {
      ShadeTileSimd<Model>(tile, worker, options, level, deferred, out, depth);
    }
    if (anySky && (deferred || level == SimdLevel::Scalar)) SkyTile(tile, worker, options, out);
    if (chunkCount > opaqueChunks) BlendTile<Model>(tile, worker, options, out);
  });
}

#define GIMBAL_INSTANTIATE(M)                                                                   \
  template void Renderer::Impl::TileStage<M>(const RenderOptions&, SimdLevel, Image&, ImageF*); \
  template bool Renderer::Impl::RasterTile<M>(int, int, const RenderOptions&, SimdLevel);
GIMBAL_FOR_EACH_MODEL(GIMBAL_INSTANTIATE)
#undef GIMBAL_INSTANTIATE

}  // namespace gimbal
