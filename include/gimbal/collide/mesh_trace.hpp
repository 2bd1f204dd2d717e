// Swept spheres through a mesh's polygon BSP (bsp/bsp_tree.hpp) and, with SlideMove
// (brush_trace.hpp), the slide move over it.
//
// A sweep moves a sphere of `radius` from `from` to `to` and finds where it first touches the
// mesh's triangles: their faces, edges and corners, each triangle by the swept sphere against
// triangle test of collide/primitives.hpp (double precision), so the contact is exact. The
// triangles tested are those of the tree's nodes whose plane the swept sphere comes within
// radius (and the tree's epsilon) of, inside the node's subtree box pushed out as much: a walk
// with an explicit stack, nearest side first, that stops at nodes the sweep reaches only after
// the best contact so far. The result means what it does for BrushTracer: the same back-off
// (kSweepBackoff) and skin (kSweepSkin), the normal out of the solid.
//
// Start solid: for a closed mesh (BspTree::Stats().closed), when the centre starts in solid
// space (the mesh's inside) farther than kSweepSkin - radius from the surface, or when the
// sphere overlaps the surface by more than kSweepSkin. A mesh that is not closed has no inside:
// sweeps still stop at its surface, from either side, but start solid then comes only from
// the overlap.
//
// Sweep is const and may run on many threads at once on one tracer.
#pragma once

#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/collide/brush_trace.hpp"
#include "gimbal/math/point3.hpp"

namespace gimbal {

class MeshTracer : public SphereTracer {
 public:
  // Takes the tree (BspTree::Build of a mesh's or a scene's world triangles).
  explicit MeshTracer(BspTree tree);

  // The first contact of the sphere moving from `from` to `to`. A negative or non-finite radius
  // is treated as 0; non-finite points give a free move (fraction 1, hit false).
  SweepHit Sweep(const point3& from, const point3& to, float radius) const override;

  const BspTree& Tree() const { return tree_; }
  // Whether the mesh is closed, so that its inside is solid space.
  bool Closed() const { return tree_.Stats().closed; }

 private:
  BspTree tree_;
};

}  // namespace gimbal
