#include "gimbal/raster/renderer.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>
#include <type_traits>

#include "frame.hpp"
#include "gimbal/core/check.hpp"
#include "gimbal/core/thread_pool.hpp"
#include "gimbal/math/batch.hpp"
#include "setup.hpp"
#include "shade_sse2.hpp"
#include "shaders.hpp"
#include "streaming.hpp"
#include "tile_avx2.hpp"

namespace gimbal {

using detail::FrameMaterial;
using detail::StoreChooser;
using detail::StreamCopy;
using detail::StreamStore;
using detail::TriSetup;
using detail::Varying;

namespace {

using detail::kNoTriangle;
using detail::kSubPixel;
using detail::kSubPixelBits;
using detail::kTileShift;
using detail::kTileSize;
constexpr uint32_t kVertexChunk = 2048;                  // vertices per vertex-stage task
constexpr uint32_t kTriangleChunk = 8192;                // input triangles per setup task
constexpr uint32_t kChunkVertices = 3 * kTriangleChunk;  // at most, per chunk
constexpr uint16_t kNoSlot = 0xFFFF;                     // Chunk::slots: an index out of range
constexpr size_t kTileSpans = 256;  // large triangles per tile whose row spans the shade pass gets
static_assert(kChunkVertices < kNoSlot);
constexpr int32_t kNoMaterial = -1, kMixed = -2;  // InstanceWork::soleMaterial
constexpr size_t kPrefetch = 4;                   // triangles ahead in a tile's bin
constexpr uint32_t kClippedVertex = 0x80000000u;
constexpr int kMaxSide = 16384;
static_assert(kMaxSide - 1 <= std::numeric_limits<int16_t>::max());  // TriSetup's box
// Screen coordinates stay within +-kGuardPixels: the edge functions' products then fit int64
// with room to spare (2^23 * 2^23 * 2).
constexpr float kGuardPixels = 16384.0f;

struct ClipVertex {
  point4 clip;
  Varying v;
};

Varying Lerp(const Varying& a, const Varying& b, float t) {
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
constexpr int kOutside = 63, kNeedsClip = 64, kNotFinite = 128;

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

}  // namespace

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
    matrix4 toClip, toView, normalMatrix;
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
    std::vector<LitColor> flat;  // flat shading: each triangle's colour, as tris (kept likewise)
    // Gouraud: each triangle's colour planes, as tris (not made for lightmapped materials with
    // textures on, which are not lit).
    std::vector<detail::GouraudPlanes> gouraud;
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

  void Prepare(const Scene& scene, const View& view, std::span<const Light> lights,
               const color4& ambient, const RenderOptions& options);
  void VertexStage(const RenderOptions& options);
  // `level`: with AVX2, eight triangles' geometry at a time (SetupGeometryAvx2).
  void SetupStage(const RenderOptions& options, SimdLevel level);
  void SetupChunk(Chunk& chunk, const RenderOptions& options, int worker, SimdLevel level);
  void ListVertices(Chunk& chunk, const Mesh& mesh, WorkerScratch& s);
  // A triangle whose vertices all project and whose `area` (ScreenArea) culling kept.
  void Emit(Chunk& chunk, int32_t material, const std::array<ScreenVertex, 3>& sv, int64_t area,
            const std::array<uint32_t, 3>& index, const LitColor& flat,
            const RenderOptions& options);
  // The rest of a triangle whose geometry `g` is set up (SetupGeometry): its remaining fields,
  // Gouraud's planes, its flat colour, its tile pairs.
  void Place(Chunk& chunk, int32_t material, const TriSetup& geometry, const Clockwise& c,
             const LitColor& flat, const RenderOptions& options);
  void ClipAndEmit(Chunk& chunk, int32_t material, const std::array<ClipVertex, 3>& tri,
                   const LitColor& flat, const RenderOptions& options);
  // The raster pass: depth and the visibility buffer, and with DrawsPlainInRaster the plain
  // triangles' colours too. Whether any triangle is left for the shade pass.
  bool RasterTile(int tile, int worker, const RenderOptions& options, SimdLevel level);
  // Fetches both cache lines of a triangle's TriSetup, and with `gouraud` its colour planes.
  static void PrefetchTriangle(const Chunk& chunk, uint32_t local, bool gouraud);
  // Whether the raster pass draws plain triangles (FrameMaterial::plain) whole: at AVX2, in the
  // shading models with an eight-lane form. A second pass over the ids cost the bunny more than
  // the pixels that one pass shades and a nearer triangle then covers (2 % of them).
  static bool DrawsPlainInRaster(const RenderOptions& options, SimdLevel level) {
    return level >= SimdLevel::AVX2 &&
           (options.shading == Shading::Flat || options.shading == Shading::Gouraud);
  }
  // A tile that no triangle touches: the background (and depth 1) straight into the frame,
  // without the tile buffers. False when some triangle does touch it.
  bool FillEmptyTile(int tile, const RenderOptions& options, Image& out, ImageF* depth);
  template <class Shader>
  void ShadeTile(int tile, int worker, const RenderOptions& options, Image& out, ImageF* depth);
  template <class Shader>
  // `deferred`: RasterTile left triangles for this pass (else it only writes the colours out).
  void ShadeTileSimd(int tile, int worker, const RenderOptions& options, SimdLevel level,
                     bool deferred, Image& out, ImageF* depth);
  LitColor FaceColor(const Chunk& chunk, int32_t material, uint32_t i0, uint32_t i1,
                     uint32_t i2) const;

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
  std::vector<WorkerScratch> scratch;
  // A tile's buffers as cleared, copied in with memcpy (which picks the widest stores the CPU
  // has; this file is built for the baseline ISA): the frame's background, and depth 1.
  alignas(64) std::array<uint32_t, kTileSize * kTileSize> clearColor;
  alignas(64) std::array<float, kTileSize * kTileSize> clearDepth;
  std::vector<uint16_t>* coverage = nullptr;  // Coverage(): count instead of depth-testing
  LightRig rig;
  detail::ShadeEnv env;
  int tilesX = 0, tilesY = 0;
  float guard = 1.0f;  // guard band in units of w
  float halfW = 0.0f, halfH = 0.0f;
};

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
                             const color4& ambient, const RenderOptions& options) {
  rig.Set(lights, ambient, view.view, options.lighting);

  // Each material twice (MaterialSlot): as it is, then for meshes with vertex colours.
  const size_t slots = scene.materials.size() + 1;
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
    f.emissiveBytes = Image::Pack(color4(m.emissive.r, m.emissive.g, m.emissive.b, 0.0f));
    materials[slots + i] = f;
    materials[slots + i].vertexDiffuse = true;
  }

  // Instances, their vertex ranges in the frame arrays, and the setup chunks.
  const matrix4 viewProjection = view.view * view.projection;
  instances.clear();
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
        addChunks(first, std::min(r.indexCount / 3, triangles - first), r.material);
      }
    }
  }
  varyings.resize(vertexCount);
  halfW = 0.5f * float(options.width);
  halfH = 0.5f * float(options.height);

  // Per-vertex materials for Gouraud lighting (the last range naming a vertex wins), for the
  // instances of more than one: the others' vertices all have their sole material.
  const bool mixed = std::any_of(instances.begin(), instances.end(),
                                 [](const InstanceWork& w) { return w.soleMaterial == kMixed; });
  if (options.shading == Shading::Gouraud && mixed) {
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
  clearColor.fill(Image::Pack(options.background));
  clearDepth.fill(1.0f);
  guard = kGuardPixels / (0.5f * float(std::max(options.width, options.height))) - 1.0f;
}

void Renderer::Impl::VertexStage(const RenderOptions& options) {
  const bool gouraud = options.shading == Shading::Gouraud;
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
      if (!gouraud) return;
      const int32_t m =
          w.soleMaterial != kMixed ? w.soleMaterial : vertexMaterial[w.vertexBase + src];
      if (m < 0) return;
      const FrameMaterial& fm = materials[size_t(m)];
      if (fm.lightmap != nullptr && options.textures) return;
      SurfaceColors colors = fm.colors;
      if (hasColors) colors.diffuse = v.diffuse;  // D3DMCS_COLOR1, Direct3D's default
      const LitColor lit = LightPoint(rig, colors, v.position, v.normal);
      v.diffuse = lit.diffuse;
      v.specular = lit.specular;
      if (fm.texture == nullptr || !options.textures) {
        // Untextured, the pixel is diffuse + specular: the sum interpolates as well as its
        // terms, and a triangle with no specular left skips that interpolation.
        v.diffuse = color4(v.diffuse.r + v.specular.r, v.diffuse.g + v.specular.g,
                           v.diffuse.b + v.specular.b, v.diffuse.a);
        v.specular = color3();
      }
    };
    Varying* out = varyings.data() + w.vertexBase + t.begin;
    if (streaming && gouraud) {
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

LitColor Renderer::Impl::FaceColor(const Chunk& chunk, int32_t material, uint32_t i0, uint32_t i1,
                                   uint32_t i2) const {
  const Varying &a = varyings[i0], &b = varyings[i1], &c = varyings[i2];
  const FrameMaterial& fm = materials[size_t(material)];
  SurfaceColors colors = fm.colors;
  const Mesh& mesh = *instances[chunk.instance].mesh;
  if (mesh.colors.size() == mesh.positions.size())
    colors.diffuse = (a.diffuse + b.diffuse + c.diffuse) * (1.0f / 3.0f);
  const point3 normal = ((b.position - a.position) ^ (c.position - a.position)).Normalized();
  return LightPoint(rig, colors, (a.position + b.position + c.position) * (1.0f / 3.0f), normal);
}

void Renderer::Impl::Emit(Chunk& chunk, int32_t material, const std::array<ScreenVertex, 3>& sv,
                          int64_t area, const std::array<uint32_t, 3>& index, const LitColor& flat,
                          const RenderOptions& options) {
  const Clockwise c(sv, area, index);
  TriSetup g;
  if (!detail::SetupGeometry(c.X, c.Y, c.z, options.width, options.height, g)) {
    ++chunk.culled;
    return;
  }
  Place(chunk, material, g, c, flat, options);
}

void Renderer::Impl::Place(Chunk& chunk, int32_t material, const TriSetup& geometry,
                           const Clockwise& c, const LitColor& flat, const RenderOptions& options) {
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
  t.material = material;
  t.opaque = t.noSpecular = false;
  if (options.shading == Shading::Gouraud) {
    if (local == chunk.gouraud.size()) chunk.gouraud.emplace_back();
    const FrameMaterial& m = materials[size_t(material)];
    if (m.lightmap == nullptr || !options.textures) {
      const Varying* v[3];
      for (int k = 0; k < 3; ++k) {
        const uint32_t i = vertex[k] & ~kClippedVertex;
        v[k] = (vertex[k] & kClippedVertex) != 0 ? &chunk.clipped[i] : &varyings[i];
      }
      if (streaming) {
        detail::GouraudPlanes g;
        detail::MakeGouraudPlanes(t, v, g);
        StreamStore(&chunk.gouraud[local], g);
      } else {
        detail::MakeGouraudPlanes(t, v, chunk.gouraud[local]);  // in place: no copy
      }
    }
  }
  if (streaming) {
    StreamStore(&chunk.tris[local], t);
  } else {
    chunk.tris[local] = t;
  }
  if (options.shading == Shading::Flat) {
    if (local == chunk.flat.size()) chunk.flat.emplace_back();
    chunk.flat[local] = flat;
  }
  for (int ty = t.minY >> kTileShift; ty <= (t.maxY >> kTileShift); ++ty)
    for (int tx = t.minX >> kTileShift; tx <= (t.maxX >> kTileShift); ++tx)
      chunk.pairs.push_back((uint64_t(ty) * uint64_t(tilesX) + uint64_t(tx)) << 32 | local);
}

void Renderer::Impl::ClipAndEmit(Chunk& chunk, int32_t material,
                                 const std::array<ClipVertex, 3>& tri, const LitColor& flat,
                                 const RenderOptions& options) {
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
    if (!sv[0].ok || !sv[1].ok || !sv[2].ok || CulledArea(area, options.cull)) {
      ++chunk.culled;
      continue;
    }
    Emit(chunk, material, sv, area,
         {base | kClippedVertex, (base + uint32_t(k)) | kClippedVertex,
          (base + uint32_t(k) + 1) | kClippedVertex},
         flat, options);
  }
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
  const bool flat = options.shading == Shading::Flat;
  // Triangles inside the guard band wait in `batch` for SetupGeometryAvx2, eight at a time, in
  // their order: a triangle to clip first takes the ones before it through.
  const bool batched = level >= SimdLevel::AVX2;
  detail::Geometry8 batch;
  struct Waiting {
    Clockwise c;
    int32_t material;
    LitColor face;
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
        Place(chunk, w8.material, out[size_t(k)], w8.c, w8.face, options);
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
    const bool planes =
        options.shading == Shading::Gouraud && (fm.lightmap == nullptr || !options.textures);
    for (uint32_t t = segment.first; t < segment.first + segment.count; ++t, slot += 3) {
      if (slot[0] == kNoSlot || slot[1] == kNoSlot || slot[2] == kNoSlot) {
        ++chunk.culled;
        continue;
      }
      const ScreenVertex &s0 = screen[slot[0]], &s1 = screen[slot[1]], &s2 = screen[slot[2]];
      // Where all three vertices project (w > 0, near the screen), the winding on screen is
      // the true one, whatever clipping the triangle still needs: culled here already.
      const int64_t area = ScreenArea(s0, s1, s2);
      if (s0.ok && s1.ok && s2.ok && CulledArea(area, options.cull)) {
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
      const LitColor face =
          flat ? FaceColor(chunk, material, index[0], index[1], index[2]) : LitColor{};
      if (((k0 | k1 | k2) & kNeedsClip) == 0) {
        // Inside the guard band (kNeedsClip clear): all three project.
        if (!batched) {
          Emit(chunk, material, {s0, s1, s2}, area, index, face, options);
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
        // Gouraud's planes read the lit colours of its vertices, which the vertex stage wrote
        // on any core: fetched while the batch fills.
        if (planes)
          for (int v = 0; v < 3; ++v) {
            const char* at = reinterpret_cast<const char*>(&varyings[index[size_t(v)]]);
            __builtin_prefetch(at + offsetof(Varying, diffuse));
            __builtin_prefetch(at + sizeof(Varying) - 1);
          }
        if (++waitingCount == 8) flush();
      } else {
        flush();
        ClipAndEmit(chunk, material,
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

void Renderer::Impl::SetupStage(const RenderOptions& options, SimdLevel level) {
  pool.Run(static_cast<int>(chunkCount),
           [&](int task, int worker) { SetupChunk(chunks[size_t(task)], options, worker, level); });
}

// The depth test of four pixels of one triangle (the scalar loop's float operations): covered
// lanes (`inside`) whose depth is <= the buffer's take the depth and the triangle's id.
struct DepthTest4 {
  __m128 zA, refX, half = _mm_set1_ps(0.5f), zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
  __m128i id4, tileX0;
  DepthTest4(const TriSetup& t, uint32_t id, int tileX)
      : zA(_mm_set1_ps(t.zA)),
        refX(_mm_set1_ps(t.refX)),
        id4(_mm_set1_epi32(static_cast<int>(id))),
        tileX0(_mm_set1_epi32(tileX)) {}
  void Group(__m128i gxs, __m128i inside, __m128 zRow, float* d, uint32_t* i) const {
    const __m128 px = _mm_add_ps(_mm_cvtepi32_ps(_mm_add_epi32(gxs, tileX0)), half);
    const __m128 z =
        _mm_min_ps(_mm_max_ps(_mm_add_ps(zRow, _mm_mul_ps(zA, _mm_sub_ps(px, refX))), zero), one);
    const __m128 old = _mm_load_ps(d);
    const __m128i pass = _mm_and_si128(inside, _mm_castps_si128(_mm_cmple_ps(z, old)));
    const __m128 passF = _mm_castsi128_ps(pass);
    _mm_store_ps(d, _mm_or_ps(_mm_and_ps(passF, z), _mm_andnot_ps(passF, old)));
    const __m128i oldId = _mm_load_si128(reinterpret_cast<const __m128i*>(i));
    _mm_store_si128(reinterpret_cast<__m128i*>(i),
                    _mm_or_si128(_mm_and_si128(pass, id4), _mm_andnot_si128(pass, oldId)));
  }
};

// Small triangles four pixels at a time: 32-bit edge functions, depth test and id writes across
// SSE2 lanes, the same comparisons and float operations as the scalar loop below.
inline void RasterSmallSse2(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1,
                            int tileX0, int tileY0, float* depth, uint32_t* ids) {
  const int gx0 = (x0 - tileX0) & ~3, gx1 = x1 - tileX0;
  const int xs = tileX0 + gx0;
  const int64_t sx = int64_t(xs) * kSubPixel + kSubPixel / 2;
  __m128i lane[3], step4[3];
  for (int k = 0; k < 3; ++k) {
    const int32_t s = t.a[k] * kSubPixel;
    lane[k] = _mm_set_epi32(3 * s, 2 * s, s, 0);
    step4[k] = _mm_set1_epi32(4 * s);
  }
  const __m128i lanes = _mm_set_epi32(3, 2, 1, 0);
  const __m128i lo = _mm_set1_epi32(x0 - tileX0 - 1), hi = _mm_set1_epi32(x1 - tileX0 + 1);
  const DepthTest4 depthTest(t, id, tileX0);
  for (int y = y0; y <= y1; ++y) {
    const int64_t sy = int64_t(y) * kSubPixel + kSubPixel / 2;
    __m128i e[3];
    for (int k = 0; k < 3; ++k)
      e[k] = _mm_add_epi32(_mm_set1_epi32(static_cast<int32_t>(t.a[k] * sx + t.b[k] * sy + t.c[k])),
                           lane[k]);
    const float dy = (float(y) + 0.5f) - t.refY;
    const __m128 zRow = _mm_set1_ps(t.z0 + t.zB * dy);
    const size_t row = size_t(y - tileY0) * kTileSize;
    for (int gx = gx0; gx <= gx1; gx += 4) {
      const __m128i gxs = _mm_add_epi32(_mm_set1_epi32(gx), lanes);
      const __m128i inRange = _mm_and_si128(_mm_cmpgt_epi32(gxs, lo), _mm_cmpgt_epi32(hi, gxs));
      const __m128i inside = _mm_andnot_si128(
          _mm_srai_epi32(_mm_or_si128(_mm_or_si128(e[0], e[1]), e[2]), 31), inRange);
      for (int k = 0; k < 3; ++k) e[k] = _mm_add_epi32(e[k], step4[k]);
      if (_mm_movemask_ps(_mm_castsi128_ps(inside)) == 0) continue;
      depthTest.Group(gxs, inside, zRow, depth + row + size_t(gx), ids + row + size_t(gx));
    }
  }
}

// Large triangles row by row: the pixels where all three edge functions are >= 0 form one span
// (SpanOfRow), depth-tested four pixels at a time.
inline void RasterLargeSse2(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1,
                            int tileX0, int tileY0, float* depth, uint32_t* ids) {
  const __m128i lanes = _mm_set_epi32(3, 2, 1, 0);
  const DepthTest4 depthTest(t, id, tileX0);
  for (int y = y0; y <= y1; ++y) {
    int lo = 0, hi = 0;
    if (!detail::SpanOfRow(t, y, x0, x1, lo, hi)) continue;
    const float dy = (float(y) + 0.5f) - t.refY;
    const __m128 zRow = _mm_set1_ps(t.z0 + t.zB * dy);
    const size_t row = size_t(y - tileY0) * kTileSize;
    const int l = lo - tileX0, h = hi - tileX0;
    const __m128i loV = _mm_set1_epi32(l - 1), hiV = _mm_set1_epi32(h + 1);
    for (int gx = l & ~3; gx <= h; gx += 4) {
      const __m128i gxs = _mm_add_epi32(_mm_set1_epi32(gx), lanes);
      const __m128i inside = _mm_and_si128(_mm_cmpgt_epi32(gxs, loV), _mm_cmpgt_epi32(hiV, gxs));
      depthTest.Group(gxs, inside, zRow, depth + row + size_t(gx), ids + row + size_t(gx));
    }
  }
}

void Renderer::Impl::PrefetchTriangle(const Chunk& chunk, uint32_t local, bool gouraud) {
  const char* tri = reinterpret_cast<const char*>(&chunk.tris[local]);
  static_assert(sizeof(TriSetup) == 128 && alignof(TriSetup) == 64);
  __builtin_prefetch(tri);
  __builtin_prefetch(tri + 64);
  if (gouraud) {
    const char* planes = reinterpret_cast<const char*>(&chunk.gouraud[local]);
    __builtin_prefetch(planes);
    __builtin_prefetch(planes + sizeof(detail::GouraudPlanes) - 1);
  }
}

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
  const bool plainHere = cover == nullptr && DrawsPlainInRaster(options, level);
  const auto plainShader =
      options.shading == Shading::Flat ? detail::Shader8::Flat : detail::Shader8::Gouraud;
  bool deferred = false;  // a triangle left for the shade pass
  size_t large = 0;       // large triangles through RasterLargeAvx2 so far
  size_t drawn = 0;
  const bool gouraud = options.shading == Shading::Gouraud;
  for (size_t c = 0; c < chunkCount; ++c) {
    const Chunk& chunk = chunks[c];
    const std::span<const uint32_t> bin = chunk.Bin(tile);
    for (size_t i = 0; i < bin.size(); ++i) {
      const uint32_t local = bin[i];
      // A tile's triangles lie all over the chunk's array (written by the setup stage, out of
      // the caches by now): fetch a few ahead, into the next chunk's bin near the end of this
      // one's (a tile's bins hold about a dozen triangles each).
      if (i + kPrefetch < bin.size()) {
        PrefetchTriangle(chunk, bin[i + kPrefetch], gouraud);
      } else if (c + 1 < chunkCount) {
        const std::span<const uint32_t> next = chunks[c + 1].Bin(tile);
        if (i + kPrefetch - bin.size() < next.size())
          PrefetchTriangle(chunks[c + 1], next[i + kPrefetch - bin.size()], gouraud);
      }
      const TriSetup& t = chunk.tris[local];
      const uint32_t id = (uint32_t(c) << 16) | local;
      const int x0 = std::max<int>(t.minX, tileX0), x1 = std::min<int>(t.maxX, tileX1);
      const int y0 = std::max<int>(t.minY, tileY0), y1 = std::min<int>(t.maxY, tileY1);
      const FrameMaterial& material = materials[size_t(t.material)];
      if (plainHere && material.plain) {
        // Only where an earlier triangle awaits the shade pass do its ids need clearing.
        drawn += detail::DrawPlainAvx2(
            plainShader, t, x0, x1, y0, y1, tileX0, tileY0, s.depth.data(), s.color.data(),
            deferred ? s.id.data() : nullptr, gouraud ? &chunk.gouraud[local] : nullptr,
            options.shading == Shading::Flat ? &chunk.flat[local] : nullptr);
        continue;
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
  return deferred;
}

template <class Shader>
void Renderer::Impl::ShadeTile(int tile, int worker, const RenderOptions& options, Image& out,
                               ImageF* depth) {
  const Shader shader;
  WorkerScratch& s = scratch[size_t(worker)];
  const int tileX0 = (tile % tilesX) * kTileSize, tileY0 = (tile / tilesX) * kTileSize;
  const int tileX1 = std::min(tileX0 + kTileSize, options.width);
  const int tileY1 = std::min(tileY0 + kTileSize, options.height);
  const uint32_t background = Image::Pack(options.background);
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
        if constexpr (std::is_same_v<Shader, detail::GouraudShader>)
          f.BeginGouraud(chunk.gouraud[id & 0xFFFFu]);
        f.flat = options.shading == Shading::Flat ? &chunk.flat[id & 0xFFFFu] : nullptr;
      }
      f.At(x, y);
      dst[x] = Image::Pack(shader.Shade(f, env));
      ++shaded;
    }
  }
  s.shaded += shaded;
}

// Triangle by triangle, in the order they were rasterized: every group of four pixels of the
// triangle's box that the visibility buffer gives it is shaded across the lanes into the tile's
// colour buffer, which starts as the background. Each pixel is shaded once, by its owner.
template <class Shader>
void Renderer::Impl::ShadeTileSimd(int tile, int worker, const RenderOptions& options,
                                   SimdLevel level, bool deferred, Image& out, ImageF* depth) {
  using Shader4 = typename detail::Simd<Shader>::type;
  const Shader shader;
  WorkerScratch& s = scratch[size_t(worker)];
  const int tileX0 = (tile % tilesX) * kTileSize, tileY0 = (tile / tilesX) * kTileSize;
  const int tileX1 = std::min(tileX0 + kTileSize, options.width);
  const int tileY1 = std::min(tileY0 + kTileSize, options.height);
  const bool plainDrawn = DrawsPlainInRaster(options, level);
  detail::Fragment4 q;
  size_t shaded = 0;
  size_t large = 0;  // as RasterTile counts them
  for (size_t c = 0; c < (deferred ? chunkCount : 0); ++c) {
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
      const LitColor* flat = options.shading == Shading::Flat ? &chunk.flat[local] : nullptr;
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
      if (level >= SimdLevel::AVX2 && !std::is_void_v<Shader4>) {
        const auto kind = std::is_same_v<Shader, detail::FlatShader> ? detail::Shader8::Flat
                                                                     : detail::Shader8::Gouraud;
        // Small triangles from their box's left edge, as RasterSmallAvx2 groups them.
        const int left = std::max<int>(t.minX, tileX0) - tileX0;
        const int start = t.small ? detail::GroupStart(left, gx1) : left & ~7;
        const detail::GouraudPlanes* planes =
            kind == detail::Shader8::Gouraud ? &chunk.gouraud[local] : nullptr;
        shaded += detail::ShadeTriangleAvx2(kind, t, id, materials[size_t(t.material)], env, start,
                                            gx1, y0, y1, tileX0, tileY0, s.id.data(),
                                            s.color.data(), spans, planes, flat);
        continue;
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
            if constexpr (std::is_same_v<Shader, detail::GouraudShader>)
              q.f.BeginGouraud(chunk.gouraud[local]);
            q.f.flat = flat;
            begun = true;
          }
          q.At(tileX0 + gx, y);
          __m128i packed;
          if constexpr (!std::is_void_v<Shader4>) {
            packed = Shader4::Shade4(q, env, active);
          } else {
            alignas(16) uint32_t lanes[4] = {0, 0, 0, 0};
            for (int i = 0; i < 4; ++i)
              if ((active & (1 << i)) != 0) lanes[i] = Image::Pack(shader.Shade(q.Lane(i), env));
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

Renderer::Renderer(const RenderOptions& options) : options_(options) {
  GIMBAL_CHECK(options.width > 0 && options.height > 0 && options.width <= kMaxSide &&
               options.height <= kMaxSide);
  impl_ = std::make_unique<Impl>(options.threads > 0 ? options.threads : AvailableCores());
}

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
  im.coverage = nullptr;
  im.streaming = im.chooser.Next();
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const SimdLevel level = std::min(o.simd.value_or(ActiveSimdLevel()), DetectSimdLevel());
  im.Prepare(scene, view, lights, ambient, o);
  im.VertexStage(o);
  const auto t1 = Clock::now();
  im.SetupStage(o, level);
  const auto t2 = Clock::now();
  const int tiles = im.tilesX * im.tilesY;
  auto run = [&](auto shader) {
    using S = decltype(shader);
    im.pool.Run(tiles, [&](int tile, int worker) {
      if (im.FillEmptyTile(tile, o, out, depth)) return;
      const bool deferred = im.RasterTile(tile, worker, o, level);
      if (level == SimdLevel::Scalar) {
        im.ShadeTile<S>(tile, worker, o, out, depth);
      } else {
        im.ShadeTileSimd<S>(tile, worker, o, level, deferred, out, depth);
      }
    });
  };
  switch (o.shading) {
    case Shading::Flat:
      run(detail::FlatShader{});
      break;
    case Shading::Gouraud:
      run(detail::GouraudShader{});
      break;
    case Shading::Phong:
      run(detail::PhongShader{});
      break;
    case Shading::Depth:
      run(detail::DepthShader{});
      break;
    case Shading::Normals:
      run(detail::NormalsShader{});
      break;
  }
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

std::vector<uint16_t> Renderer::Coverage(const Scene& scene, const View& view) {
  Impl& im = *impl_;
  std::vector<uint16_t> counts(size_t(options_.width) * size_t(options_.height), 0);
  im.Prepare(scene, view, scene.lights, scene.ambient, options_);
  im.VertexStage(options_);
  im.SetupStage(options_, std::min(options_.simd.value_or(ActiveSimdLevel()), DetectSimdLevel()));
  im.coverage = &counts;
  im.pool.Run(im.tilesX * im.tilesY, [&](int tile, int worker) {
    im.RasterTile(tile, worker, options_, SimdLevel::Scalar);
  });
  im.coverage = nullptr;
  return counts;
}

}  // namespace gimbal
