// The part of a sweep near a plane, shared by the walks through a level's BSP and a mesh's.
#pragma once

#include <algorithm>
#include <limits>

namespace gimbal::detail {

// A centre moving as g(t) = gA + t gD, its signed distance to a node's plane, over [t0, t1]:
// [f0, f1] is where it is within `off` of the front half-space (g >= -off), [b0, b1] where it
// is within `off` of the back (g <= off). An empty part has its start above its end.
struct PlaneBand {
  double f0, f1, b0, b1;

  PlaneBand(double gA, double gD, double off, double t0, double t1)
      : f0(t0), f1(t1), b0(t0), b1(t1) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    if (gD == 0) {
      if (gA < -off) f0 = kInf;
      if (gA > off) b0 = kInf;
      return;
    }
    const double tf = (-off - gA) / gD, tb = (off - gA) / gD;
    if (gD > 0) {
      f0 = std::max(f0, tf);
      b1 = std::min(b1, tb);
    } else {
      f1 = std::min(f1, tf);
      b0 = std::max(b0, tb);
    }
  }
  bool Front() const { return f0 <= f1; }
  bool Back() const { return b0 <= b1; }
};

}  // namespace gimbal::detail
