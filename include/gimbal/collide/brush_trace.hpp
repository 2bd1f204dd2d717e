// Swept spheres through a level's collision world (scene/brushes.hpp) and the slide move.
//
// A sweep moves a sphere of `radius` from `from` to `to` and finds where it first touches a
// solid brush (contents & kContentsMoveSolid) or, optionally, a solid patch triangle. The
// contact is exact for the sphere's Minkowski sum with each convex brush: the brush's faces
// pushed out by the radius, cylinders about its edges and balls about its corners (the edges and
// corners are found once, at construction, by clipping each side's plane by the others). The
// brushes come from the leaves of the level's own BSP tree that the sweep passes within
// `radius` of (a walk with an explicit stack); patches from a bounding-volume tree of their
// triangles. Radius 0 is a ray. The arithmetic is double precision on float data.
//
// Sweep is const and may run on many threads at once on one tracer (each thread keeps its own
// scratch space).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "gimbal/math/point3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

// How far, measured along the contact normal, a stopped sphere is kept from the surface it
// touches: 1/8 unit where the sweep meets the surface at up to 60 degrees from its normal;
// steeper (grazing) sweeps step back at most 0.25 along the sweep instead. A stopped sphere is
// thus never more than 0.25 short of touching.
constexpr float kSweepBackoff = 0.125f;
// A sphere closer than its radius minus this to a solid starts in solid. Inside that skin (as
// a stopped sphere may be after rounding) it may move away or along the surface, not into it.
constexpr float kSweepSkin = 1.0f / 64.0f;

struct SweepHit {
  bool hit = false;         // touched something (or started in solid)
  bool startSolid = false;  // the sphere at `from` overlaps a solid by more than kSweepSkin
  // Where the sphere stops: the fraction of the segment and the centre there, backed off from
  // the contact by kSweepBackoff; 1 and `to` when the move is free, 0 and `from` in solid.
  float fraction = 1.0f;
  point3 point;
  // The fraction at which the sphere touches (not backed off); 1 when free.
  double touchFraction = 1.0;
  // Out of the solid at the contact (for start solid: the way out nearest the start); zero when
  // the move is free.
  point3 normal;
};

enum class CollideWorld { Brushes, All };  // All: brushes and patch surfaces

struct TracerStats {
  size_t solidBrushes = 0;  // brushes with volume that are solid for movement
  size_t edges = 0, corners = 0;
  size_t patchTriangles = 0;  // non-degenerate solid patch triangles
};

// What the slide move needs of a world: the first contact of a swept sphere, with the
// meaning of SweepHit above (kSweepBackoff, kSweepSkin). BrushTracer and MeshTracer
// (mesh_trace.hpp) are two; Sweep must be safe to call from several threads at once.
class SphereTracer {
 public:
  virtual ~SphereTracer() = default;
  virtual SweepHit Sweep(const point3& from, const point3& to, float radius) const = 0;

 protected:
  SphereTracer() = default;
  SphereTracer(const SphereTracer&) = default;
  SphereTracer& operator=(const SphereTracer&) = default;
};

class BrushTracer : public SphereTracer {
 public:
  // Reads `scene.collision` (and, for CollideWorld::All, the patch triangles of its mesh) and
  // copies what it needs: the scene may go away afterwards.
  explicit BrushTracer(const Scene& scene, CollideWorld world = CollideWorld::All);
  ~BrushTracer() override;
  BrushTracer(BrushTracer&&) noexcept;
  BrushTracer& operator=(BrushTracer&&) noexcept;

  // The first contact of the sphere moving from `from` to `to`. A negative or non-finite radius
  // is treated as 0; non-finite points give a free move (fraction 1, hit false).
  SweepHit Sweep(const point3& from, const point3& to, float radius) const override;

  const TracerStats& Stats() const;
  // Every solid brush's faces as triangles (fans of its face polygons), front facing outward,
  // and the solid patch triangles when the world is All: the surfaces Sweep collides with.
  std::vector<std::array<point3, 3>> Triangles() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One time step of the slide move: the body moves with `velocity` for `seconds`, and each time
// it touches it stops at the contact, its velocity loses the part into the surface (into two
// surfaces: it keeps only the part along their crease; three stop it) and it goes on with the
// time left, up to `maxBumps` contacts. It never ends in solid and never passes through a
// wall: it only moves along sweeps that found no contact before their end. Any SphereTracer
// will do: the brushes of a level or a mesh's polygon BSP.
struct SlideStep {
  point3 end;
  point3 velocity;           // after clipping, for the next step
  std::vector<point3> hits;  // the centre at each contact, in order
  bool startSolid = false;   // the body started in solid and did not move
};
SlideStep SlideMove(const SphereTracer& tracer, const point3& start, const point3& velocity,
                    float radius, float seconds, int maxBumps = 4);

}  // namespace gimbal
