// A level's collision world as its file stores it: convex brushes (each the intersection of its
// sides' back half-spaces) filed into the leaves of a BSP tree of planes. The Quake III reader
// fills it (the world model's brushes only); `collide` (brush_trace.hpp) sweeps spheres
// through it. Every index was validated by the reader; the frame is gimbal's, as the meshes'.
#pragma once

#include <cstdint>
#include <vector>

#include "gimbal/math/plane3.hpp"

namespace gimbal {

// Contents flags of Quake III's texture lump.
constexpr uint32_t kContentsSolid = 0x1;
constexpr uint32_t kContentsPlayerClip = 0x10000;
// Solid for movement: what a moving body collides with.
constexpr uint32_t kContentsMoveSolid = kContentsSolid | kContentsPlayerClip;

struct BrushNode {
  uint32_t plane = 0;  // index into BrushWorld::planes
  // >= 0: a node (always of a higher index than this one); < 0: leaf -(child + 1).
  // children[0] is the plane's front (n . p + d >= 0), children[1] its back.
  int32_t children[2] = {0, 0};
};

struct BrushLeaf {
  uint32_t firstLeafBrush = 0, leafBrushCount = 0;  // a range of BrushWorld::leafBrushes
};

struct BrushSide {
  uint32_t plane = 0;  // the brush lies on this plane's back side
};

struct Brush {
  uint32_t firstSide = 0, sideCount = 0;  // a range of BrushWorld::sides
  uint32_t contents = 0;                  // kContents* flags of the brush's texture
};

struct BrushWorld {
  std::vector<plane3> planes;  // n . p + d = 0, unit n
  // Node 0 is the root; no nodes and one leaf is a tree that is a single leaf; no leaves at
  // all is an empty world.
  std::vector<BrushNode> nodes;
  std::vector<BrushLeaf> leaves;
  std::vector<uint32_t> leafBrushes;  // indices into `brushes`
  std::vector<Brush> brushes;         // the world model's brushes only
  std::vector<BrushSide> sides;
  // Triangles of the patch surfaces whose contents are solid for movement: three indices a
  // triangle into meshes[patchMesh].positions, as tessellated for the scene.
  int patchMesh = -1;
  std::vector<uint32_t> patchIndices;

  bool Empty() const { return brushes.empty() && patchIndices.empty(); }
};

}  // namespace gimbal
