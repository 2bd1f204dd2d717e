// The last step the tracers share (brush_trace.hpp, mesh_trace.hpp): a first contact at t of
// the centre's path a + t d becomes a SweepHit, backed off from the surface.
#pragma once

#include <algorithm>
#include <cmath>

#include "gimbal/collide/brush_trace.hpp"

namespace gimbal::detail {

// `out` comes in free (hit false, point `to`); t <= 1 is the touch and n, unit, points out of
// the solid there. Backs off along the sweep so that the gap along the normal is
// kSweepBackoff, stepping back at most twice that along the sweep.
inline void FinishSweep(SweepHit& out, const point3& from, const double a[3], const double d[3],
                        double t, const double n[3]) {
  out.hit = true;
  out.touchFraction = t;
  out.normal = {static_cast<float>(n[0]), static_cast<float>(n[1]), static_cast<float>(n[2])};
  const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (len > 0) {
    const double cosine = std::max(-(n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) / len, 0.5);
    const double back = kSweepBackoff / cosine / len;
    const double f = std::max(0.0, t - back);
    out.fraction = static_cast<float>(f);
    out.point = {static_cast<float>(a[0] + d[0] * f), static_cast<float>(a[1] + d[1] * f),
                 static_cast<float>(a[2] + d[2] * f)};
  } else {
    out.fraction = 0.0f;
    out.point = from;
  }
}

}  // namespace gimbal::detail
