// Private to rt: the bounding volume hierarchy behind AccelKind::Bvh. A binary tree built with
// the binned surface area heuristic, collapsed to four children a node with their boxes side by
// side (one SSE2 register per bound and axis), over leaves of one or two blocks of four
// triangles stored side by side too, so that one ray meets four boxes or four triangles in one
// pass of vector instructions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "gimbal/math/hit3.hpp"
#include "gimbal/math/ray3.hpp"
#include "gimbal/math/triangle3.hpp"

namespace gimbal {
class ThreadPool;
}

namespace gimbal::detail {

// A node's reference to a child: a node index, a leaf (kLeafBit | (blocks - 1) << kBlockShift |
// first block), or kEmptyChild for an unused slot.
constexpr uint32_t kLeafBit = 0x80000000u;
constexpr uint32_t kEmptyChild = 0xFFFFFFFFu;
constexpr int kBlockShift = 27;
constexpr uint32_t kFirstMask = (1u << kBlockShift) - 1;
constexpr int kMaxLeafTriangles = 8;  // two blocks
// The build's bound on the depth of a four-wide tree (see bvh_build.cpp), which sizes the
// traversal's stack: three children wait at most a level.
constexpr size_t kMaxWideDepth = 80;

inline bool IsLeaf(uint32_t ref) { return (ref & kLeafBit) != 0; }
inline uint32_t LeafFirst(uint32_t ref) { return ref & kFirstMask; }
inline uint32_t LeafBlocks(uint32_t ref) { return ((ref & ~kLeafBit) >> kBlockShift) + 1; }

// Four children's boxes, lo[axis][child] and hi[axis][child], widened outward at the build so
// that rounding in the traversal's slab test cannot lose a triangle the exact test hits. An
// unused slot has lo = +infinity and hi = -infinity, which every ray misses.
struct alignas(16) BvhNode4 {
  float lo[3][4];
  float hi[3][4];
  uint32_t child[4];
};
static_assert(sizeof(BvhNode4) == 112);

// Four triangles: p[vertex][axis][lane], and each one's index in the world soup. An unused lane
// has NaN vertices (never hit) and id kNoId.
struct alignas(16) TriBlock4 {
  float p[3][3][4];
  uint32_t id[4];

  triangle3 Triangle(int lane) const {
    return triangle3(point3(p[0][0][lane], p[0][1][lane], p[0][2][lane]),
                     point3(p[1][0][lane], p[1][1][lane], p[1][2][lane]),
                     point3(p[2][0][lane], p[2][1][lane], p[2][2][lane]));
  }
};
static_assert(sizeof(TriBlock4) == 160);

struct Bvh4 {
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // the bounds of everything in it (not widened)
  std::vector<BvhNode4> nodes;
  std::vector<TriBlock4> blocks;
  uint32_t root = kEmptyChild;  // a node, a leaf, or empty
  size_t leaves = 0;
  size_t maxDepth = 0;  // of the four-wide tree, the root at 1
  size_t Bytes() const {
    return nodes.size() * sizeof(BvhNode4) + blocks.size() * sizeof(TriBlock4);
  }
};

// Builds over `tris` (their indices are the ids the hits report) on `pool`. Triangles that no
// ray hits (degenerate, or with a vertex that is not finite) are left out. The tree is the same
// for any thread count.
Bvh4 BuildBvh4(std::span<const triangle3> tris, ThreadPool& pool);

// The top level of a scene of instances: a tree whose leaves are single instances, leaf ref
// kLeafBit | instance (LeafFirst gives it back). Boxes that are empty or not finite are left
// out.
struct InstanceBox {
  float lo[3], hi[3];
  uint32_t instance;
};
Bvh4 BuildInstanceBvh4(std::span<const InstanceBox> boxes, ThreadPool& pool);

// One instance of a two-level scene: its mesh's tree, and for a matrix other than the identity
// the inverse that takes rays into the mesh's space and the cofactor matrix that takes normals
// out (det * inverse transpose of the 3x3 part: the world triangle's (b - a) ^ (c - a)).
struct BvhInstance {
  const Bvh4* mesh = nullptr;
  bool identity = true;
  float toObject[4][3] = {};  // rows 1-3: the 3x3 part, row 4: the translation
  float cofactor[3][3] = {};
};

// The closest hit and any hit, as the brute-force loop over the same triangles finds them (t, u,
// v, and in `primitive` the triangle's id; ties to the lower id), with the normal of the
// triangle hit. With `instances` null, `bvh` is a tree of triangles (the hit's instance is
// kNoId); else a tree of instances (BuildInstanceBvh4) whose leaves index `instances`, and ties
// go to the lower (instance, id). `path` picks the instructions: Scalar (the reference), SSE2,
// or AVX2 (eight triangles at a time); callers pass only paths the CPU has.
enum class BvhPath { Scalar, Sse2, Avx2 };
bool BvhIntersect(const Bvh4& bvh, const BvhInstance* instances, const ray3& r, BvhPath path,
                  hit3& hit);
bool BvhIntersectP(const Bvh4& bvh, const BvhInstance* instances, const ray3& r, BvhPath path);

}  // namespace gimbal::detail
