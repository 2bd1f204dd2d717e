// What the per-pixel models (Phong and the debugging views) share: nothing at the vertex or at
// setup; each pixel computes its colour from the interpolated vertices (Shade, the model's
// own), with no SIMD form: the SIMD shade pass runs Shade lane by lane.
#pragma once

#include "shaders.hpp"

namespace gimbal::detail {

struct PerPixel {
  // At the vertex.
  static constexpr bool kLitVertices = false;

  // At setup.
  using Face = NoFace;
  using Record = NoRecord;
  static NoFace MakeFace(const LightRig&, const FrameMaterial&, bool, const Varying&,
                         const Varying&, const Varying&) {
    return {};
  }
  static bool ReadsVertices(const FrameMaterial&, bool) { return false; }
  static void MakeRecord(TriSetup&, const Varying* const[3], NoFace, const FrameMaterial&, bool,
                         bool, NoRecord&) {}
  static constexpr bool kPrefetchRecord = false;

  // At the fragment (Shade: the model's).
  static void Begin(Fragment&, const NoRecord*) {}
  static constexpr bool kFourLanes = false, kEightLanes = false;
};

}  // namespace gimbal::detail
