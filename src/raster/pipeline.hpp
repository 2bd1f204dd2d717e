// The renderer's state and what its stages share: the frame's instances, vertex tasks and setup
// chunks, each worker's scratch, and the clip-space and screen-space vertex helpers. The stages
// live in files of their own, in pipeline order:
//   prepare.cpp       the frame: materials, instances, vertex tasks, setup chunks;
//   vertex_stage.cpp  1. vertices to view space and clip space, lit where the model says;
//   setup_stage.cpp   2. triangles: projection, culling, fixed-point setup, binning into tiles
//                        (setup.hpp, with eight at a time in setup_avx2.cpp);
//   clip.cpp          2. the triangles that cross the near or far plane or the guard band;
//   tile_stage.cpp    3. tiles: the raster pass (scalar reference, raster_sse2.hpp, the AVX2
//                        pass in raster_avx2.cpp, plain triangles drawn whole in
//                        plain_avx2.cpp) and the shade pass (the model's Shade, the scalar
//                        reference, on shaders.hpp's Fragment; its Shade4 on shade_sse2.hpp;
//                        shade_avx2.cpp), the AVX2 kernels declared in tile_avx2.hpp; the AVX2
//                        files share lanes_avx2.hpp, sample_avx2.hpp and shade_avx2.hpp, and
//                        take the models' eight-lane forms from model_*_avx2.hpp;
//   renderer.cpp      the public Renderer: the stages in order, the statistics.
// Every stage takes the frame's shading model (models.hpp: one file per model) as a template
// parameter; renderer.cpp picks it, once per frame.
#pragma once

#include <emmintrin.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <tuple>
#include <vector>

#include "frame.hpp"
#include "gimbal/core/thread_pool.hpp"
#include "gimbal/raster/renderer.hpp"
#include "models.hpp"
#include "setup.hpp"
#include "shaders.hpp"
#include "streaming.hpp"
#include "tile_avx2.hpp"

namespace gimbal {
namespace detail {

inline constexpr uint32_t kVertexChunk = 2048;                  // vertices per vertex-stage task
inline constexpr uint32_t kTriangleChunk = 8192;                // input triangles per setup task
inline constexpr uint32_t kChunkVertices = 3 * kTriangleChunk;  // at most, per chunk
inline constexpr uint16_t kNoSlot = 0xFFFF;  // Chunk::slots: an index out of range
inline constexpr size_t kTileSpans =
    256;  // large triangles per tile whose row spans the shade pass gets
static_assert(kChunkVertices < kNoSlot);
inline constexpr int32_t kNoMaterial = -1, kMixed = -2;  // InstanceWork::soleMaterial
inline constexpr size_t kPrefetch = 4;                   // triangles ahead in a tile's bin
inline constexpr uint32_t kClippedVertex = 0x80000000u;
inline constexpr int kMaxSide = 16384;
static_assert(kMaxSide - 1 <= std::numeric_limits<int16_t>::max());  // TriSetup's box
// Screen coordinates stay within +-kGuardPixels: the edge functions' products then fit int64
// with room to spare (2^23 * 2^23 * 2).
inline constexpr float kGuardPixels = 16384.0f;

struct ClipVertex {
  point4 clip;
  Varying v;
};

inline Varying Lerp(const Varying& a, const Varying& b, float t) {
  Varying r;
  r.position = a.position + (b.position - a.position) * t;
  r.normal = a.normal + (b.normal - a.normal) * t;
  r.uv0 = {a.uv0.u + (b.uv0.u - a.uv0.u) * t, a.uv0.v + (b.uv0.v - a.uv0.v) * t};
  r.uv1 = {a.uv1.u + (b.uv1.u - a.uv1.u) * t, a.uv1.v + (b.uv1.v - a.uv1.v) * t};
  r.diffuse = a.diffuse + (b.diffuse - a.diffuse) * t;
  r.specular = a.specular + (b.specular - a.specular) * t;
  return r;
}

// A vertex after the divide by w and the viewport: fixed-point position, depth and 1/w. Not ok
// when w <= 0 or the position is far outside the guard band (such triangles are clipped first;
// this only rejects what no clipping could fix).
struct ScreenVertex {
  int32_t X = 0, Y = 0;
  float z = 0.0f, invW = 0.0f;
  bool ok = false;
};

inline ScreenVertex Project(const point4& p, float halfW, float halfH) {
  ScreenVertex v;
  if (!(p.w > 0.0f)) return v;
  v.invW = 1.0f / p.w;
  const float sx = (p.x * v.invW + 1.0f) * halfW;
  const float sy = (1.0f - p.y * v.invW) * halfH;
  v.z = p.z * v.invW;
  if (!(std::fabs(sx) <= kGuardPixels * 1.5f && std::fabs(sy) <= kGuardPixels * 1.5f)) return v;
  // Round to nearest (cvtss2si under the default rounding mode, as lrint).
  v.X = _mm_cvt_ss2si(_mm_set_ss(sx * float(kSubPixel)));
  v.Y = _mm_cvt_ss2si(_mm_set_ss(sy * float(kSubPixel)));
  v.ok = true;
  return v;
}

// A clip-space vertex against the frustum, with the scalar comparisons across SSE2 lanes: bits
// kOutside for the planes it is outside of (x < -w, x > w, y < -w, y > w, z < 0, z > w),
// kNeedsClip when it is outside the near or far plane or the guard band (|x| or |y| > g w),
// kNotFinite when a coordinate is NaN or infinite.
inline constexpr int kOutside = 63, kNeedsClip = 64, kNotFinite = 128;

inline int Classify(const point4& c, float g) {
  const __m128 v = _mm_loadu_ps(&c.x);
  const __m128 w = _mm_shuffle_ps(v, v, _MM_SHUFFLE(3, 3, 3, 3));
  if (_mm_movemask_ps(_mm_cmpunord_ps(_mm_sub_ps(v, v), _mm_setzero_ps())) != 0) return kNotFinite;
  // Lanes x, y, z (w's lane is masked off): -w, -w, 0 (z < 0 * w is z < 0).
  const int below = _mm_movemask_ps(_mm_cmplt_ps(v, _mm_mul_ps(w, _mm_set_ps(0, 0, -1, -1)))) & 7;
  const int above = _mm_movemask_ps(_mm_cmpgt_ps(v, w)) & 7;
  const __m128 magnitude = _mm_andnot_ps(_mm_set1_ps(-0.0f), v);
  const int guard = _mm_movemask_ps(_mm_cmpgt_ps(magnitude, _mm_mul_ps(_mm_set1_ps(g), w))) & 3;
  return below | (above << 3) | (((below | above) & 4) != 0 || guard != 0 ? kNeedsClip : 0);
}

// Twice the signed area of a screen triangle in fixed point; > 0: clockwise on the y-down
// screen (a front face).
inline int64_t ScreenArea(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c) {
  return (int64_t(b.X) - a.X) * (int64_t(c.Y) - a.Y) - (int64_t(b.Y) - a.Y) * (int64_t(c.X) - a.X);
}

// A triangle's vertices in clockwise order on the y-down screen (by the sign of its ScreenArea),
// as the setup takes them: fixed-point position, depth, 1/w and place (Emit's `index`).
struct Clockwise {
  int32_t X[3], Y[3];
  float z[3], invW[3];
  uint32_t vertex[3];
  Clockwise() = default;
  Clockwise(const std::array<ScreenVertex, 3>& sv, int64_t area,
            const std::array<uint32_t, 3>& index) {
    const size_t order[3] = {0, area < 0 ? 2u : 1u, area < 0 ? 1u : 2u};
    for (int k = 0; k < 3; ++k) {
      const ScreenVertex& v = sv[order[k]];
      X[k] = v.X;
      Y[k] = v.Y;
      z[k] = v.z;
      invW[k] = v.invW;
      vertex[k] = index[order[k]];
    }
  }
};

inline bool CulledArea(int64_t area, CullMode cull) {
  return area == 0 || (cull == CullMode::CCW && area < 0) || (cull == CullMode::CW && area > 0);
}

}  // namespace detail

using detail::Classify;
using detail::ClipVertex;
using detail::Clockwise;
using detail::CulledArea;
using detail::FrameMaterial;
using detail::kChunkVertices;
using detail::kClippedVertex;
using detail::kGuardPixels;
using detail::kMaxSide;
using detail::kMixed;
using detail::kNeedsClip;
using detail::kNoMaterial;
using detail::kNoSlot;
using detail::kNotFinite;
using detail::kNoTriangle;
using detail::kOutside;
using detail::kPrefetch;
using detail::kSubPixel;
using detail::kSubPixelBits;
using detail::kTileShift;
using detail::kTileSize;
using detail::kTileSpans;
using detail::kTriangleChunk;
using detail::kVertexChunk;
using detail::Lerp;
using detail::Project;
using detail::ScreenArea;
using detail::ScreenVertex;
using detail::StoreChooser;
using detail::StreamCopy;
using detail::StreamStore;
using detail::TriSetup;
using detail::Varying;

struct Renderer::Impl {
  explicit Impl(int threads)
      : pool(threads), chooser(threads > 1), scratch(static_cast<size_t>(threads)) {
    for (WorkerScratch& w : scratch) {
      w.clip.resize(kChunkVertices);
      w.spans.resize(kTileSpans + 1);
      w.screen.resize(kChunkVertices);
      w.outcode.resize(kChunkVertices);
    }
  }

  struct InstanceWork {
    const Mesh* mesh = nullptr;
    matrix4 toClip, toView;
    gimbal::normalMatrix normalMatrix;
    uint32_t vertexBase = 0;
    int32_t soleMaterial = kNoMaterial;  // the one material of all its triangles, or kMixed
  };
  struct VertexTask {
    uint32_t instance, begin, end;
  };
  // Up to kTriangleChunk triangles of one instance's mesh, as runs of one material each (a level
  // has thousands of small surfaces: the tiles walk every chunk's bins). Chunks are set up on
  // different threads, each writing its own: a cache line apart.
  struct Segment {
    uint32_t first, count;  // triangles
    int32_t material;
  };
  struct alignas(64) Chunk {
    uint32_t instance = 0, count = 0;
    std::vector<Segment> segments;
    // The chunk's triangles are tris[0, triCount): the array keeps its elements from frame to
    // frame, so that a new triangle overwrites one instead of zeroing it first.
    std::vector<TriSetup> tris;
    uint32_t triCount = 0;
    // The shading model's record of each triangle (Model::Record), as tris (kept likewise).
    detail::ModelRecords records;
    template <class Model>
    std::vector<typename Model::Record>& Records() {
      return std::get<std::vector<typename Model::Record>>(records);
    }
    // Triangle `local`'s record, or null for a model that keeps none.
    template <class Model>
    const typename Model::Record* RecordOf(uint32_t local) const {
      if constexpr (detail::kHasRecord<Model>) {
        return std::get<std::vector<typename Model::Record>>(records).data() + local;
      } else {
        return nullptr;
      }
    }
    std::vector<Varying> clipped;
    struct Fixup {
      uint32_t triangle, vertex;  // tris[triangle].v0 = &clipped[vertex]
    };
    std::vector<Fixup> fixups;
    // The vertices its triangles use, which the chunk's own task transforms to clip space and
    // projects: so the setup reads what its own core just wrote, never another core's results
    // (expensive to move between cores). `vertices` holds their mesh indices once each; `slots`
    // each triangle corner's place in it (segment order; kNoSlot: out of range). Both are kept
    // across frames and rebuilt when `source`, the indices they were built from, or
    // `sourceVertexCount`, the mesh's vertex count, no longer match.
    std::vector<uint32_t> vertices;
    std::vector<uint16_t> slots;
    std::vector<uint32_t> source;
    size_t sourceVertexCount = 0;
    // Binning: (tile, triangle) pairs as emitted, then grouped by tile in one array (per-tile
    // vectors would put different chunks' small allocations side by side in the heap, and the
    // threads writing them would share cache lines).
    std::vector<uint64_t> pairs;     // tile << 32 | index into tris
    std::vector<uint32_t> binStart;  // per tile, and one past the last: where its run starts
    std::vector<uint32_t> binned;    // indices into tris by tile, in order within a tile
    std::span<const uint32_t> Bin(int tile) const {
      return {binned.data() + binStart[size_t(tile)],
              binStart[size_t(tile) + 1] - binStart[size_t(tile)]};
    }
    size_t clippedTriangles = 0, culled = 0;
  };
  struct WorkerScratch {
    // The vertex stage's view-space positions and normals. Aligned to a cache line: the batch
    // kernels take single points up to their output's first aligned one, rounded unlike their
    // fused multiply-adds, so every worker's buffer must start alike (tasks start at multiples
    // of 64 points) for a vertex's colour not to depend on the worker.
    alignas(64) std::array<point3, kVertexChunk> a, b;
    std::vector<point4> clip;          // the current chunk's vertices (Chunk::vertices)
    std::vector<ScreenVertex> screen;  // and their projections
    std::vector<uint8_t> outcode;      // and Classify's bits
    size_t shaded = 0;                 // pixels this frame's tiles shaded on this worker
    std::vector<uint16_t> slotOf;      // ListVertices: per mesh vertex, kNoSlot between uses
    // The AVX2 raster pass's row spans of the tile's large triangles, in bin order (the shade
    // pass walks the same order); the one past kTileSpans takes the rest and is not read.
    std::vector<detail::RowSpans> spans;
    alignas(64) std::array<float, kTileSize * kTileSize> depth;
    alignas(64) std::array<uint32_t, kTileSize * kTileSize> id;
    alignas(64) std::array<uint32_t, kTileSize * kTileSize> color;
  };

  // The stages take the frame's shading model (models.hpp) as `Model`. `litVertices`: the
  // model's kLitVertices.
  void Prepare(const Scene& scene, const View& view, std::span<const Light> lights,
               const color4& ambient, const RenderOptions& options, bool litVertices);
  template <class Model>
  void VertexStage(const RenderOptions& options);
  // `level`: with AVX2, eight triangles' geometry at a time (SetupGeometryAvx2).
  template <class Model>
  void SetupStage(const RenderOptions& options, SimdLevel level);
  template <class Model>
  void SetupChunk(Chunk& chunk, const RenderOptions& options, int worker, SimdLevel level);
  void ListVertices(Chunk& chunk, const Mesh& mesh, WorkerScratch& s);
  // A triangle whose vertices all project and whose `area` (ScreenArea) culling kept; `face`:
  // what the model took from the whole triangle (Model::MakeFace).
  template <class Model>
  void Emit(Chunk& chunk, int32_t material, const std::array<ScreenVertex, 3>& sv, int64_t area,
            const std::array<uint32_t, 3>& index, const typename Model::Face& face,
            const RenderOptions& options);
  // The rest of a triangle whose geometry `g` is set up (SetupGeometry): its remaining fields,
  // the model's record (Model::MakeRecord), its tile pairs.
  template <class Model>
  void Place(Chunk& chunk, int32_t material, const TriSetup& geometry, const Clockwise& c,
             const typename Model::Face& face, const RenderOptions& options);
  template <class Model>
  void ClipAndEmit(Chunk& chunk, int32_t material, const std::array<ClipVertex, 3>& tri,
                   const typename Model::Face& face, const RenderOptions& options);
  // The raster pass: depth and the visibility buffer, and with DrawsPlainInRaster the plain
  // triangles' colours too. Whether any triangle is left for the shade pass.
  template <class Model>
  bool RasterTile(int tile, int worker, const RenderOptions& options, SimdLevel level);
  // Fetches both cache lines of a triangle's TriSetup, and with Model::kPrefetchRecord its
  // record.
  template <class Model>
  static void PrefetchTriangle(const Chunk& chunk, uint32_t local);
  // Whether the raster pass draws plain triangles (FrameMaterial::plain) whole: at AVX2, in the
  // shading models with an eight-lane form. A second pass over the ids cost the bunny more than
  // the pixels that one pass shades and a nearer triangle then covers (2 % of them).
  template <class Model>
  static bool DrawsPlainInRaster(SimdLevel level) {
    return level >= SimdLevel::AVX2 && Model::kEightLanes;
  }
  // The sky pass of a tile (after its shade pass, before BlendTile): every pixel whose
  // visibility-buffer triangle has a sky cube (FrameMaterial::skyCube) shows the cube's texel
  // along the pixel centre's ray, bilinear in level 0.
  void SkyTile(int tile, int worker, const RenderOptions& options, Image& out);
  // Sorts `blended` and appends its chunks (Prepare).
  void AddBlendedChunks();
  // The blend pass of a tile: the blended chunks' triangles in order, each pixel depth-tested
  // against the tile's depth (not written), shaded by the model's scalar Shade and blended into
  // `out` (BlendPixel), after the tile's opaque colours are there.
  template <class Model>
  void BlendTile(int tile, int worker, const RenderOptions& options, Image& out);
  // Stage 3 over every tile.
  template <class Model>
  void TileStage(const RenderOptions& options, SimdLevel level, Image& out, ImageF* depth);
  // A tile that no triangle touches: the background (and depth 1) straight into the frame,
  // without the tile buffers. False when some triangle does touch it.
  bool FillEmptyTile(int tile, const RenderOptions& options, Image& out, ImageF* depth);
  template <class Model>
  void ShadeTile(int tile, int worker, const RenderOptions& options, Image& out, ImageF* depth);
  // `deferred`: RasterTile left triangles for this pass (else it only writes the colours out).
  template <class Model>
  void ShadeTileSimd(int tile, int worker, const RenderOptions& options, SimdLevel level,
                     bool deferred, Image& out, ImageF* depth);

  ThreadPool pool;
  // Whether this frame writes its triangles, and Gouraud's vertices, with streaming stores
  // (StoreChooser). Those are read by the tiles on every core, and the next frame writes them
  // again: plain stores must first take each line back from the core that read it. Where the
  // cores are far apart that is slow (a setup chunk took 1.7 times as long as on one thread, a
  // lighting vertex task 2 to 3 times), and streaming stores, which skip it, made the bunny 13 %
  // faster; where they share a cache, the reads from memory that streaming leaves made it 5 %
  // slower. This machine's virtual cores have been both, minutes apart. The vertices are
  // streamed only with Gouraud shading, whose setup reads only their colours (fetched a few
  // triangles ahead, for the colour planes) and whose plain triangles' tiles read none of
  // them: flat shading's reads them
  // straight back (the face colour), and Phong's and the debugging views' vertex stage is a
  // copy, which streamed was slower (ctf_inyard's copied vertices: 0.45 ms instead of 0.3).
  // Gouraud copies a level's lightmapped vertices too: there the chooser's timing decides.
  bool streaming = false;
  StoreChooser chooser;
  std::vector<InstanceWork> instances;
  std::vector<VertexTask> vertexTasks;
  std::vector<Varying> varyings;
  std::vector<int32_t> vertexMaterial;  // mixed instances: -1 where no triangle uses it
  // The scene's, then the default one; then all of them again for meshes with vertex colours.
  std::vector<FrameMaterial> materials;
  std::vector<Chunk> chunks;
  size_t chunkCount = 0;
  // Chunks [0, opaqueChunks) hold the opaque triangles, the rest the blended ones, far to near
  // (FrameMaterial::blend; BlendTile draws them after the tile's opaque colours are done).
  size_t opaqueChunks = 0;
  bool anySky = false;  // some material has a sky cube
  matrix4 clipToWorld;  // the inverse of view * projection, for the sky's rays
  struct BlendedTriangle {
    uint32_t instance, triangle;
    int32_t material;
    float depth;  // view-space z of its centroid
  };
  std::vector<BlendedTriangle> blended;
  std::vector<WorkerScratch> scratch;
  // A tile's buffers as cleared, copied in with memcpy (which picks the widest stores the CPU
  // has; this file is built for the baseline ISA): the frame's background, and depth 1.
  alignas(64) std::array<uint32_t, kTileSize * kTileSize> clearColor;
  alignas(64) std::array<float, kTileSize * kTileSize> clearDepth;
  std::vector<uint16_t>* coverage = nullptr;  // CountCoverage: count instead of depth-testing
  LightRig rig;
  detail::ShadeEnv env;
  int tilesX = 0, tilesY = 0;
  float guard = 1.0f;  // guard band in units of w
  float halfW = 0.0f, halfH = 0.0f;
};

}  // namespace gimbal
