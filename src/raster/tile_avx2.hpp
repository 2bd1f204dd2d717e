// The tile stage eight pixels at a time with AVX2, for CPUs that have it (SimdLevel::AVX2 and
// up; the caller checks). Every kernel repeats the SSE2 kernels' float operations in the same
// order, so all of them give the scalar reference's bytes; tests compare them. The buffers are
// a tile's (kTileSize wide, 32-byte aligned rows). The kernels live by stage: the raster pass in
// raster_avx2.cpp, the shade pass in shade_avx2.cpp, plain triangles in plain_avx2.cpp; what
// they share in lanes_avx2.hpp (eight-lane basics), sample_avx2.hpp (texture sampling) and
// shade_avx2.hpp (the shading models' eight-lane forms).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "frame.hpp"
#include "model_flat.hpp"
#include "model_gouraud.hpp"
#include "shaders.hpp"

namespace gimbal::detail {

// A large triangle's covered columns in each row of a tile, [lo, hi] in tile coordinates (lo > hi:
// none), as the raster pass found them: the shade pass visits only those groups.
struct RowSpans {
  uint8_t lo[kTileSize], hi[kTileSize];
};

// Depth-tests the covered pixels of `t` in [x0, x1] x [y0, y1] (screen pixels inside the tile at
// (tileX0, tileY0)); the pixels that pass take its depth and `id`. Small triangles
// (TriSetup::small) by edge functions, large ones by exact spans per row. With a cut-out
// material `cut` (FrameMaterial::alphaTest), only where its texture's alpha is >= 1/2.
void RasterSmallAvx2(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1, int tileX0,
                     int tileY0, float* depth, uint32_t* ids, const FrameMaterial* cut);
// RasterLargeAvx2 also records each row's span in `spans` (RowSpans), for the shade pass.
void RasterLargeAvx2(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1, int tileX0,
                     int tileY0, float* depth, uint32_t* ids, const FrameMaterial* cut,
                     RowSpans& spans);

// Where the groups of eight pixels covering tile columns [left, right] start: at `left` (so a
// box up to 8 wide is one group a row), or further left where groups from there would run past
// the tile's row. At most 7 columns left of `left`.
inline int GroupStart(int left, int right) {
  return std::min(left, kTileSize - 8 * ((right - left) / 8 + 1));
}

// Shades the pixels of rows [y0, y1] and tile columns [gx0, gx1] that the visibility buffer
// `ids` gives triangle `id`, writing them to `color`, with the model's eight-lane form
// (Form8<Model>); returns how many. Groups start at gx0 (GroupStart or a multiple of 8) and stay
// inside the row; with `spans` (a large triangle's), only those of each row's span, from a
// multiple of 8. For textured and lightmapped materials: plain ones are drawn by DrawPlainAvx2
// instead. The last argument is the triangle's record (the model's Record).
size_t ShadeTriangleAvx2(FlatModel, const TriSetup& t, uint32_t id, const FrameMaterial& m,
                         const ShadeEnv& env, int gx0, int gx1, int y0, int y1, int tileX0,
                         int tileY0, const uint32_t* ids, uint32_t* color, const RowSpans* spans,
                         const LitColor* flat);
size_t ShadeTriangleAvx2(GouraudModel, const TriSetup& t, uint32_t id, const FrameMaterial& m,
                         const ShadeEnv& env, int gx0, int gx1, int y0, int y1, int tileX0,
                         int tileY0, const uint32_t* ids, uint32_t* color, const RowSpans* spans,
                         const GouraudPlanes* planes);

// Draws a plain triangle (FrameMaterial::plain) in one pass, without the visibility buffer:
// the covered pixels of [x0, x1] x [y0, y1] that pass the depth test take its depth and its
// colour in `color`, the model's Shade's bytes (Form8<Model>::Plain; the last argument is the
// triangle's record). With `ids`, their ids become kNoTriangle: no triangle the shade pass draws
// owns them any more. Returns how many pixels it drew.
size_t DrawPlainAvx2(FlatModel, const TriSetup& t, int x0, int x1, int y0, int y1, int tileX0,
                     int tileY0, float* depth, uint32_t* color, uint32_t* ids,
                     const LitColor* flat);
size_t DrawPlainAvx2(GouraudModel, const TriSetup& t, int x0, int x1, int y0, int y1, int tileX0,
                     int tileY0, float* depth, uint32_t* color, uint32_t* ids,
                     const GouraudPlanes* planes);

}  // namespace gimbal::detail
