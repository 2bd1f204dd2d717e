// The tile stage eight pixels at a time with AVX2, for CPUs that have it (SimdLevel::AVX2 and
// up; the caller checks). Every kernel repeats the SSE2 kernels' float operations in the same
// order, so all of them give the scalar reference's bytes; tests compare them. The buffers are
// a tile's (kTileSize wide, 32-byte aligned rows).
#pragma once

#include <cstddef>
#include <cstdint>

#include "frame.hpp"
#include "shaders.hpp"

namespace gimbal::detail {

// Depth-tests the covered pixels of `t` in [x0, x1] x [y0, y1] (screen pixels inside the tile at
// (tileX0, tileY0)); the pixels that pass take its depth and `id`. Small triangles
// (TriSetup::small) by edge functions, large ones by exact spans per row. With a cut-out
// material `cut` (FrameMaterial::alphaTest), only where its texture's alpha is >= 1/2.
void RasterSmallAvx2(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1, int tileX0,
                     int tileY0, float* depth, uint32_t* ids, const FrameMaterial* cut);
void RasterLargeAvx2(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1, int tileX0,
                     int tileY0, float* depth, uint32_t* ids, const FrameMaterial* cut);

// The shaders with an eight-lane form.
enum class Shader8 { Flat, Gouraud };

// Shades the pixels of rows [y0, y1] and tile columns [gx0, gx1] (gx0 <= kTileSize - 8) that the
// visibility buffer `ids` gives triangle `id`, writing them to `color`; returns how many.
size_t ShadeTriangleAvx2(Shader8 shader, const TriSetup& t, uint32_t id, const FrameMaterial& m,
                         const ShadeEnv& env, int gx0, int gx1, int y0, int y1, int tileX0,
                         int tileY0, const uint32_t* ids, uint32_t* color);

}  // namespace gimbal::detail
