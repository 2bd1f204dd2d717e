// The polygon BSP tree of the seed text: a node's plane is the plane of one of the scene's
// polygons, the polygons lying in it stay at the node, and the rest go to the front or the back
// child, split in two by plane3::Split where they span it. Where no polygon's plane divides a
// set well (a convex piece has all its faces behind each of them, so polygon planes alone make
// a chain as deep as its face count, built in quadratic time), the node's plane is instead
// axis-aligned, through the median of the polygons' centres, and divides the set in two
// non-empty halves: such a node may hold no polygon, and never has a leaf child. It answers the
// spatial questions of a game: what is in front of what from an eye (painter's order), what a ray
// or a segment hits first, whether anything blocks a line of sight, whether a point is inside a
// closed mesh, and how deep a sphere sinks into the surface.
//
// Leaves: a child with no polygons left is a leaf, empty on the front side and solid on the
// back (normals point out of closed meshes, so the back side is inside). For a closed mesh the
// solid leaves are exactly its inside; for an open one (a level's triangle soup) the leaves
// still order and accelerate queries, but "solid" means nothing.
//
// Robustness: the epsilon that decides "on the plane" is relative to the scene's size and to
// the float spacing of its largest coordinate (Epsilon()). Build, queries and destruction use
// explicit stacks and flat arrays: no recursion that input can deepen, so no stack overflow on
// any input. Each node removes at least the polygon its plane came from, so the depth is at
// most the polygon count. Triangles with no area (computed in double) are dropped at the start
// (`degenerate` in the stats): no ray hits them, and they have no plane.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "gimbal/math/aabb3.hpp"
#include "gimbal/math/bsphere3.hpp"
#include "gimbal/math/hit3.hpp"
#include "gimbal/math/plane3.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/math/ray3.hpp"
#include "gimbal/math/triangle3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

// How each node's plane is chosen. The candidates are `candidates` polygons drawn at random
// from the node's set (all of them when it has fewer), each scored against `sample` polygons
// drawn from the set (all when fewer): cost = splitWeight * spanning + |front - back|, the
// lowest wins. The axis plane competes with the same cost and is taken when it costs less
// than half the best polygon's. Sampling keeps a node's cost bounded: large inputs build in
// about N log N.
struct BspOptions {
  int candidates = 12;
  int sample = 128;
  float splitWeight = 8.0f;
  uint32_t seed = 1;  // the same input, options and seed build the same tree
};

struct BspStats {
  size_t nodes = 0;
  size_t emptyLeaves = 0, solidLeaves = 0;
  size_t maxDepth = 0;     // nodes on the longest root-to-leaf path
  size_t polygonsIn = 0;   // triangles kept (with area)
  size_t degenerate = 0;   // triangles dropped: no area
  size_t polygonsOut = 0;  // pieces stored at the nodes
  size_t splits = 0;       // polygons split in two
  bool closed = false;     // every edge of the input shared by exactly two triangles
  double buildMs = 0.0;
};

// The deepest contact of a sphere with the surface (BspTree::Contact).
struct SphereContact {
  float depth = 0.0f;  // how far the sphere must move along `normal` to just touch
  point3 normal;       // unit, the direction that frees the sphere
  point3 point;        // the surface point nearest the centre
  uint32_t triangle = hit3::kNoId;
  bool centreInside = false;  // the centre is in solid space (closed meshes only)
};

class BspTree {
 public:
  // Child links: >= 0 a node index (always greater than its parent's), else a leaf.
  static constexpr int32_t kEmpty = -1, kSolid = -2;

  struct Node {
    plane3 plane;
    int32_t front = kEmpty, back = kSolid;
    uint32_t firstPolygon = 0, polygonCount = 0;          // pieces in this plane
    uint32_t firstTriangleRef = 0, triangleRefCount = 0;  // their source triangles, once each
    aabb3 bounds;                                         // of every piece in the subtree
  };
  // A convex piece of source triangle `triangle`, its vertices in the triangle's winding.
  struct Polygon {
    uint32_t firstVertex = 0, vertexCount = 0;
    uint32_t triangle = 0;
  };

  BspTree() = default;

  // `triangles[i]` becomes source triangle i.
  static BspTree Build(std::span<const triangle3> triangles, const BspOptions& options = {});
  // Every instance's triangles in world space, instance after instance, each mesh's in index
  // order: source triangle ids count through them (SourceOf maps back).
  static BspTree Build(const Scene& scene, const BspOptions& options = {});

  const BspStats& Stats() const { return stats_; }
  float Epsilon() const { return epsilon_; }
  bool Empty() const { return nodes_.empty(); }
  // The root is node 0; an empty tree has no nodes (every point is empty space).
  std::span<const Node> Nodes() const { return nodes_; }
  std::span<const Polygon> Polygons() const { return polygons_; }
  std::span<const point3> Vertices() const { return vertices_; }
  std::span<const uint32_t> TriangleRefs() const { return triangleRefs_; }
  // Source triangles, indexed by id (degenerate ones too, so ids stay the input's).
  std::span<const triangle3> Triangles() const { return triangles_; }

  // For a tree built from a Scene: the instance and the triangle within its mesh.
  struct Source {
    uint32_t instance = 0, triangle = 0;
  };
  Source SourceOf(uint32_t triangle) const;

  // The first hit within [r.tMin, r.tMax]: the watertight test of the math core on the source
  // triangles, so the answer is brute force's over all triangles, bit for bit (t, u, v of the
  // source triangle; `primitive` its id). A segment a -> b is the ray (a, b - a, 0, 1).
  std::optional<hit3> Intersect(const ray3& r) const;
  // Whether anything is hit (line of sight), stopping at the first.
  bool IntersectP(const ray3& r) const;
  // In solid space: meaningful for closed meshes. A point within Epsilon() of a node's plane
  // follows the front side.
  bool IsSolid(const point3& p) const;
  // The surface point nearest to p within maxDistance, or nothing.
  std::optional<SphereContact> Nearest(const point3& p, float maxDistance) const;
  // The sphere against the surface: empty when it touches nothing. For a closed mesh whose
  // solid space holds the centre, the contact is the way out (depth = radius + distance to the
  // surface), however deep the centre is; otherwise depth = radius - distance. A sphere of
  // radius 0 touches only when its centre is on the surface (within Epsilon()).
  std::optional<SphereContact> Contact(const bSphere3& s) const;

  // Painter's order: every piece, farthest first (BackToFront) or nearest first, as seen from
  // `eye`; `out` is overwritten with polygon indices. Pieces in a node's plane come between
  // its two sides, the eye's side last (first for FrontToBack).
  void BackToFront(const point3& eye, std::vector<uint32_t>& out) const;
  void FrontToBack(const point3& eye, std::vector<uint32_t>& out) const;

  // For the file reader (bsp_file.hpp), which validates what it passes in.
  struct Parts {
    std::vector<Node> nodes;
    std::vector<Polygon> polygons;
    std::vector<point3> vertices;
    std::vector<uint32_t> triangleRefs;
    std::vector<triangle3> triangles;
    std::vector<uint32_t> instanceFirstTriangle;  // prefix sums; empty for a plain triangle list
    BspStats stats;
    float epsilon = 0.0f;
  };
  explicit BspTree(Parts parts);
  const std::vector<uint32_t>& InstanceFirstTriangle() const { return instanceFirstTriangle_; }

 private:
  void Order(const point3& eye, bool backToFront, std::vector<uint32_t>& out) const;
  template <class Visit>
  void Walk(const ray3& r, Visit&& visit) const;

  std::vector<Node> nodes_;
  std::vector<Polygon> polygons_;
  std::vector<point3> vertices_;
  std::vector<uint32_t> triangleRefs_;
  std::vector<triangle3> triangles_;
  std::vector<uint32_t> instanceFirstTriangle_;
  std::vector<aabb3> pieceBounds_;  // per node: of its own pieces, with Epsilon()'s margin
  BspStats stats_;
  float epsilon_ = 0.0f;
};

}  // namespace gimbal
