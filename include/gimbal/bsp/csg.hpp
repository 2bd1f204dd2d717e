// Constructive solid geometry: union, difference and intersection of closed meshes through
// polygon BSP trees.
//
// Method: each operand's triangles build a solid BSP tree of its own (csg.cpp: a node's plane is
// one of its polygons' planes, or an axis plane on which no polygon lies; back leaves are solid,
// front leaves empty). Each operand's triangles are then pushed down the other's tree and cut by
// plane3::Split at every node they span, and each piece ends in a leaf: outside or inside the
// other solid. A piece lying in a node's plane goes to one side by a rule: with "same to the
// front" a piece on the other's boundary facing the same way counts as outside and one facing
// the other way as inside; with "same to the back" the reverse. Two passes with both rules tell
// the four cases apart (outside, inside, on the boundary facing the same way or the opposite
// way), and each operation keeps:
//
//   union         A: outside or same     B: outside
//   intersection  A: inside or same      B: inside
//   difference    A: outside or opposite B: inside, turned inside out
//
// so coincident faces are kept once, from A, and faces that touch back to back vanish (two boxes
// sharing a face: their union has no face inside, their intersection is empty).
//
// Closing the result: the pieces' vertices are welded within the epsilon (a spatial hash), every
// welded vertex lying on a piece's edge (within the epsilon, strictly between its ends) is
// inserted into that edge, which resolves the T-junctions where one operand's pieces meet the
// other's, a piece that then walks a vertex twice is cut into its loops and loops with no area
// (two-vertex folds, what a zero-area sliver becomes) are dropped, and each piece is
// triangulated as a fan from a corner that gives no zero-area triangle (from its centroid when
// no corner does). Where a piece meets the other surface at a grazing angle, the two seams can
// still part by more than the epsilon and leave a thin crack: a small cycle of edges used only
// one way (within 100 epsilons) is closed with the reversed cycle. Every edge of the result is
// then shared by exactly two triangles, once each way (CsgStats::closed says whether it is).
// Known limit: surfaces that cross each other at grazing angles all over (a 48 x 24 sphere
// against itself turned by 0.05 radian) leave about a hundred open or doubled edges, and
// CsgStats::closed is false.
//
// Robustness: the epsilon (CsgStats::epsilon) is relative to the inputs' size and to the float
// spacing of their largest coordinate, as BspTree's is: max(1e-5 size, 16 ulp(largest)). The
// cuts decide "on a plane" within an eighth of it (at least 4 ulp), so that seams cut at an
// angle stay within it of each other. Building, clipping and every other pass use explicit
// stacks and flat arrays: no recursion that input can deepen.
//
// Input: each operand must be closed and consistently oriented, with normals pointing out:
// after welding vertices by position, every edge is shared by exactly two triangles, once in
// each direction, and the signed volume is positive. Triangles whose corners repeat a position
// are ignored; other zero-area triangles take part in that test but not in the trees. Otherwise
// std::invalid_argument names the operand ("A: ..." or "B: ...") and what is wrong.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "gimbal/math/triangle3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

enum class CsgOperation { Union, Difference, Intersection };

// "union", "difference", "intersection".
const char* ToString(CsgOperation op);

struct CsgStats {
  size_t trianglesA = 0, trianglesB = 0;  // input triangles with area
  size_t nodesA = 0, nodesB = 0;          // nodes of each operand's tree
  size_t depthA = 0, depthB = 0;          // nodes on the longest root-to-leaf path
  size_t piecesKept = 0;                  // pieces of both operands that the operation keeps
  size_t verticesWelded = 0;              // distinct vertices after welding
  size_t tJunctions = 0;                  // vertices inserted into edges
  size_t foldsDropped = 0;                // zero-area loops dropped
  size_t cracksFilled = 0;                // thin holes along grazing seams closed
  size_t centroidFans = 0;                // pieces triangulated from their centroid
  size_t triangles = 0;                   // in the result
  bool closed = false;  // every edge shared by two triangles, once each way (true when empty)
  float epsilon = 0.0f;
  double ms = 0.0;
};

// The closed mesh of `a op b`: welded positions shared by index (no normals), one MeshRange with
// material 0. An empty result (disjoint intersection, difference of equal solids) has no
// triangles. Throws std::invalid_argument for an operand that is not a closed, outward-facing
// mesh.
Mesh Csg(std::span<const triangle3> a, std::span<const triangle3> b, CsgOperation op,
         CsgStats* stats = nullptr);

// The same on every instance's world-space triangles of two scenes: a scene with the result as
// its one mesh, one instance at the identity and one default material.
Scene Csg(const Scene& a, const Scene& b, CsgOperation op, CsgStats* stats = nullptr);

}  // namespace gimbal
