// A hook for gimbal's own tests of the fill rule, kept out of the public headers.
#pragma once

#include <cstdint>
#include <vector>

#include "gimbal/raster/renderer.hpp"

namespace gimbal::detail {

// How many times each pixel of an options.width x options.height frame is covered by the
// triangles of `scene` that survive clipping and culling, with no depth test (row-major, top row
// first), rasterized by the scalar reference on options.threads threads.
std::vector<uint16_t> CountCoverage(const RenderOptions& options, const Scene& scene,
                                    const View& view);

}  // namespace gimbal::detail
