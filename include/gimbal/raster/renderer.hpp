// The transformation pipeline and the software rasterizer: object -> world -> view -> clip
// (clipped against the near and far planes and a guard band) -> divide by w -> viewport, then
// a z-buffer and one of the shading models.
//
// How a frame is drawn (all stages share a pool of N threads; the image does not depend on N):
//  1. vertices: world * view * projection in batches (the math core's SIMD path), view-space
//     positions and normals, Gouraud colours;
//  2. triangles: clipping, perspective divide, viewport, back-face culling, 8-bit sub-pixel
//     fixed-point setup (with Gouraud's colour planes), binning into 64x64 tiles in submission
//     order;
//  3. tiles: each tile is rasterized (top-left fill rule, depth test less-or-equal, depth in
//     [0, 1]) into a tile-local depth and triangle-id buffer, then every covered pixel is shaded
//     once with perspective-correct attributes (a visibility buffer: no shading of hidden
//     fragments). Where colours cost less than that second pass (flat or Gouraud shading of
//     untextured triangles, with AVX2), the raster pass shades the pixels that pass the depth
//     test itself.
// Buffers live in the Renderer and are reused: after the first frame of a size, drawing does
// not allocate unless the scene grows.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "gimbal/core/cpu.hpp"
#include "gimbal/math/color.hpp"
#include "gimbal/math/matrix4.hpp"
#include "gimbal/scene/scene.hpp"
#include "gimbal/shade/image.hpp"
#include "gimbal/shade/lighting.hpp"
#include "gimbal/shade/view.hpp"

namespace gimbal {

// flat: the seed's Lambert model, lit once per triangle with its face normal; gouraud: lit per
// vertex, colours interpolated; phong: normals and positions interpolated, lit per pixel;
// depth: grey from the view distance (white at the near plane, black at the far one, on a log
// scale); normals: the view-space normal as 0.5 + 0.5 * n.
enum class Shading { Flat, Gouraud, Phong, Depth, Normals };

// Which screen-space winding is culled. Front faces are clockwise on the y-down screen, so
// CullMode::CCW (Direct3D's default) culls back faces.
enum class CullMode { None, CW, CCW };

struct RenderOptions {
  int width = 1280, height = 720;
  Shading shading = Shading::Gouraud;
  CullMode cull = CullMode::CCW;
  color4 background = color4::Black;
  int threads = 0;  // 0: the cores this process may run on (AvailableCores)
  LightingOptions lighting;
  bool textures = true;  // diffuse textures and lightmaps
  // The tile stage's instruction set: SSE2 (four pixels at a time), AVX2 and up (eight), or the
  // scalar reference they all mirror (the same bytes out). Unset: ActiveSimdLevel(), which
  // GIMBAL_SIMD lowers; never above what the CPU supports.
  std::optional<SimdLevel> simd;
  // false: depth decides nothing; triangles are drawn in submission order (instance after
  // instance, each mesh's ranges and triangles in order), each pixel showing the last triangle
  // that covers it (the painter's algorithm, bsp/painter.hpp). Every triangle is then set up at
  // depth 0, so the less-or-equal test of every tile path (scalar, SSE2, AVX2, plain, cut-out)
  // passes on every covered pixel: the z-buffered paths run unchanged, and the depth output
  // holds 0 where a triangle was drawn and 1 (cleared) where none was.
  bool depthTest = true;
};

struct RenderStats {
  size_t trianglesIn = 0;       // over instances
  size_t trianglesClipped = 0;  // that needed clipping (the rest were inside the guard band)
  size_t trianglesCulled = 0;   // back faces, zero-area and fully outside
  size_t trianglesDrawn = 0;    // after clipping, set up and binned
  // Covered pixels, each shaded once; where the raster pass shades plain triangles itself, also
  // those that a nearer triangle drawn later covers again.
  size_t pixelsShaded = 0;
  // Wall time of each stage, in milliseconds.
  double vertexMs = 0.0, setupMs = 0.0, tileMs = 0.0;
  // Whether the frame wrote its vertices and triangles with streaming stores (more than one
  // thread: the renderer picks plain or streaming stores by timing frames of each).
  bool streamingStores = false;
};

class Renderer {
 public:
  explicit Renderer(const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const RenderOptions& Options() const { return options_; }
  int ThreadCount() const;

  // Draws every instance of `scene` lit by `lights` (world space) and `ambient` (D3DRS_AMBIENT)
  // into `out` (resized to the options' size). `depth`, when given, receives the z-buffer
  // (1 channel, 1 where nothing was drawn).
  void Render(const Scene& scene, const View& view, std::span<const Light> lights,
              const color4& ambient, Image& out, ImageF* depth = nullptr,
              RenderStats* stats = nullptr);
  // The scene's own lights and ambient.
  void Render(const Scene& scene, const View& view, Image& out, ImageF* depth = nullptr,
              RenderStats* stats = nullptr);

  struct Impl;

 private:
  RenderOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gimbal
