// Building the polygon BSP tree: sampled splitter choice, splitting with plane3::Split, an
// explicit work stack, subtree bounds bottom-up.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <unordered_map>
#include <utility>

#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/core/check.hpp"
#include "random.hpp"

namespace gimbal {
namespace {

using Random = detail::SplitMix;

bool Finite(const point3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// The triangle's plane from its double-precision normal, or an invalid plane (n = 0) for a
// triangle with no area or with coordinates that are not finite.
plane3 TrianglePlane(const triangle3& t) {
  if (!Finite(t.a) || !Finite(t.b) || !Finite(t.c)) return {};
  const double ux = double(t.b.x) - t.a.x, uy = double(t.b.y) - t.a.y, uz = double(t.b.z) - t.a.z;
  const double vx = double(t.c.x) - t.a.x, vy = double(t.c.y) - t.a.y, vz = double(t.c.z) - t.a.z;
  const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
  if (!(len > 0.0) || !std::isfinite(len)) return {};
  const double cx = (double(t.a.x) + t.b.x + t.c.x) / 3.0,
               cy = (double(t.a.y) + t.b.y + t.c.y) / 3.0,
               cz = (double(t.a.z) + t.b.z + t.c.z) / 3.0;
  const point3 n(float(nx / len), float(ny / len), float(nz / len));
  return {n, float(-(nx * cx + ny * cy + nz * cz) / len)};
}

struct EdgeKey {
  point3 a, b;
  bool operator==(const EdgeKey& o) const { return a == o.a && b == o.b; }
};
struct EdgeHash {
  size_t operator()(const EdgeKey& k) const {
    uint32_t w[6];
    std::memcpy(w, &k.a, 12);
    std::memcpy(w + 3, &k.b, 12);
    uint64_t h = 1469598103934665603ull;
    for (uint32_t x : w) h = (h ^ x) * 1099511628211ull;
    return size_t(h);
  }
};

// Closed: each directed edge appears once and its reverse once (vertices welded by value).
bool IsClosed(std::span<const triangle3> tris, std::span<const plane3> planes) {
  std::unordered_map<EdgeKey, int, EdgeHash> edges;
  edges.reserve(tris.size() * 3);
  size_t kept = 0;
  for (size_t i = 0; i < tris.size(); ++i) {
    if (!planes[i].IsValid()) continue;
    ++kept;
    const std::array<point3, 3> v = {tris[i].a, tris[i].b, tris[i].c};
    for (int e = 0; e < 3; ++e)
      if (++edges[{v[size_t(e)], v[size_t((e + 1) % 3)]}] > 1) return false;
  }
  if (kept == 0) return false;
  for (const auto& [key, count] : edges)
    if (edges.find({key.b, key.a}) == edges.end()) return false;
  return true;
}

struct WorkPolygon {
  uint32_t first, count, triangle;
};

struct Builder {
  const BspOptions& options;
  std::span<const triangle3> triangles;
  std::vector<plane3> planes;  // per source triangle
  float epsilon = 0.0f;
  std::vector<point3> pool;  // vertices of the work polygons
  std::vector<WorkPolygon> work;
  Random random;
  BspTree::Parts out;

  std::span<const point3> Vertices(uint32_t p) const {
    return {pool.data() + work[p].first, work[p].count};
  }

  // Score of one candidate plane against a sample of the set.
  float Cost(const plane3& plane, std::span<const uint32_t> set, std::span<const uint32_t> sample) {
    size_t front = 0, back = 0, spanning = 0;
    auto classify = [&](uint32_t p) {
      switch (plane.Classify(Vertices(p), epsilon)) {
        case PlaneSide::Front:
          ++front;
          break;
        case PlaneSide::Back:
          ++back;
          break;
        case PlaneSide::Spanning:
          ++spanning;
          break;
        case PlaneSide::Coplanar:
          break;
      }
    };
    if (sample.empty()) {
      for (uint32_t p : set) classify(p);
    } else {
      for (uint32_t p : sample) classify(p);
    }
    const float balance = std::abs(float(front) - float(back));
    return options.splitWeight * float(spanning) + balance;
  }

  struct Choice {
    plane3 plane;
    bool fromPolygon;
    float cost;
  };

  Choice ChoosePlane(std::span<const uint32_t> set, std::vector<uint32_t>& sample) {
    const size_t candidates = size_t(std::max(1, options.candidates));
    const size_t sampleSize = size_t(std::max(1, options.sample));
    sample.clear();
    if (set.size() > sampleSize)
      for (size_t i = 0; i < sampleSize; ++i) sample.push_back(set[random.Below(set.size())]);
    uint32_t best = set[0];
    float bestCost = std::numeric_limits<float>::infinity();
    const size_t count = std::min(candidates, set.size());
    for (size_t i = 0; i < count; ++i) {
      const uint32_t p = set.size() > candidates ? set[random.Below(set.size())] : set[i];
      const float cost = Cost(planes[work[p].triangle], set, sample);
      if (cost < bestCost) {
        bestCost = cost;
        best = p;
      }
    }
    return {planes[work[best].triangle], true, bestCost};
  }

  // The plane across the longest axis of the polygons' centres, through their median: for sets
  // that no polygon's plane divides (a convex piece has every face's neighbours behind it).
  std::optional<Choice> AxisPlane(std::span<const uint32_t> set, std::span<const uint32_t> sample) {
    const std::span<const uint32_t> from = sample.empty() ? set : sample;
    std::vector<point3> centres;
    centres.reserve(from.size());
    aabb3 box;
    for (uint32_t p : from) {
      point3 c;
      for (const point3& v : Vertices(p)) c += v;
      centres.push_back(c / float(work[p].count));
      box.Expand(centres.back());
    }
    const int axis = box.LongestAxis();
    if (!(box.Extent()[axis] > 2.0f * epsilon)) return std::nullopt;
    std::vector<float> coord(centres.size());
    for (size_t i = 0; i < centres.size(); ++i) coord[i] = centres[i][axis];
    std::nth_element(coord.begin(), coord.begin() + ptrdiff_t(coord.size() / 2), coord.end());
    point3 n;
    n[axis] = 1.0f;
    const plane3 plane(n, -coord[coord.size() / 2]);
    return Choice{plane, false, Cost(plane, set, sample)};
  }

  // Sorts `set` by `plane`: in it (the splitter's own triangle always), in front, behind, and
  // split in two. Returns the number of polygons split.
  size_t Partition(const Choice& choice, std::span<const uint32_t> set,
                   std::vector<uint32_t>& coplanar, std::vector<uint32_t>& front,
                   std::vector<uint32_t>& back) {
    const plane3& plane = choice.plane;
    coplanar.clear();
    front.clear();
    back.clear();
    size_t splits = 0;
    for (uint32_t p : set) {
      // Sides are decided within epsilon; a polygon that spans the plane is then cut exactly
      // (plane3::Split with no tolerance), so that its two pieces tile it. Cut with the
      // tolerance, a polygon nearly parallel to the plane would put a wide strip into both.
      const PlaneSide side = plane.Classify(Vertices(p), epsilon);
      if (side == PlaneSide::Spanning) plane.Split(Vertices(p), frontPart, backPart, 0.0f);
      // The splitter's own triangle is in its plane by construction, rounding aside: keep it
      // here, so that every node removes at least one polygon.
      const plane3& own = planes[work[p].triangle];
      if (side == PlaneSide::Coplanar ||
          (choice.fromPolygon && own.n == plane.n && own.d == plane.d)) {
        coplanar.push_back(p);
      } else if (side == PlaneSide::Front) {
        front.push_back(p);
      } else if (side == PlaneSide::Back) {
        back.push_back(p);
      } else {
        ++splits;
        for (const std::vector<point3>* part : {&frontPart, &backPart}) {
          const WorkPolygon piece{uint32_t(pool.size()), uint32_t(part->size()), work[p].triangle};
          pool.insert(pool.end(), part->begin(), part->end());
          work.push_back(piece);
          (part == &frontPart ? front : back).push_back(uint32_t(work.size() - 1));
        }
      }
    }
    return splits;
  }

  std::vector<point3> frontPart, backPart;

  void Run() {
    struct Item {
      int32_t parent;  // -1 for the root
      bool front;
      uint32_t depth;
      std::vector<uint32_t> set;
    };
    std::vector<Item> stack;
    {
      Item root{-1, true, 1, {}};
      for (uint32_t i = 0; i < uint32_t(work.size()); ++i) root.set.push_back(i);
      if (root.set.empty()) return;
      stack.push_back(std::move(root));
    }
    std::vector<uint32_t> sample, coplanar;
    while (!stack.empty()) {
      Item item = std::move(stack.back());
      stack.pop_back();
      const int32_t index = int32_t(out.nodes.size());
      if (item.parent >= 0) {
        BspTree::Node& parent = out.nodes[size_t(item.parent)];
        (item.front ? parent.front : parent.back) = index;
      }
      out.stats.maxDepth = std::max<size_t>(out.stats.maxDepth, item.depth);
      Choice choice = ChoosePlane(item.set, sample);
      // An axis plane where the best polygon leaves one side nearly empty: it must divide the
      // set, so that it has no leaf of its own (a leaf's side is known only under a polygon).
      std::optional<Choice> axis;
      if (item.set.size() > 8) axis = AxisPlane(item.set, sample);
      std::vector<uint32_t> front, back;
      size_t splits = 0;
      if (axis && axis->cost < 0.5f * choice.cost) {
        splits = Partition(*axis, item.set, coplanar, front, back);
        if (front.empty() || back.empty()) {
          axis.reset();
        } else {
          choice = *axis;
        }
      } else {
        axis.reset();
      }
      if (!axis) splits = Partition(choice, item.set, coplanar, front, back);
      out.stats.splits += splits;
      const plane3 plane = choice.plane;
      BspTree::Node node;
      node.plane = plane;
      node.front = BspTree::kEmpty;
      node.back = BspTree::kSolid;
      node.firstPolygon = uint32_t(out.polygons.size());
      node.polygonCount = uint32_t(coplanar.size());
      node.firstTriangleRef = uint32_t(out.triangleRefs.size());
      for (uint32_t p : coplanar) {
        const WorkPolygon& w = work[p];
        out.polygons.push_back({uint32_t(out.vertices.size()), w.count, w.triangle});
        out.vertices.insert(out.vertices.end(), pool.begin() + w.first,
                            pool.begin() + w.first + w.count);
        out.triangleRefs.push_back(w.triangle);
      }
      std::sort(out.triangleRefs.begin() + node.firstTriangleRef, out.triangleRefs.end());
      out.triangleRefs.erase(
          std::unique(out.triangleRefs.begin() + node.firstTriangleRef, out.triangleRefs.end()),
          out.triangleRefs.end());
      node.triangleRefCount = uint32_t(out.triangleRefs.size()) - node.firstTriangleRef;
      out.nodes.push_back(node);
      // Back first on the stack: the front side is built next, so a subtree's nodes are
      // contiguous and every child's index is above its parent's.
      if (!back.empty()) stack.push_back({index, false, item.depth + 1, std::move(back)});
      if (!front.empty()) stack.push_back({index, true, item.depth + 1, std::move(front)});
    }
  }
};

}  // namespace

BspTree::BspTree(Parts parts)
    : nodes_(std::move(parts.nodes)),
      polygons_(std::move(parts.polygons)),
      vertices_(std::move(parts.vertices)),
      triangleRefs_(std::move(parts.triangleRefs)),
      triangles_(std::move(parts.triangles)),
      instanceFirstTriangle_(std::move(parts.instanceFirstTriangle)),
      stats_(parts.stats),
      epsilon_(parts.epsilon) {
  // The rays' walk skips a node's triangles where the ray passes wide of its pieces.
  pieceBounds_.resize(nodes_.size());
  const point3 pad(epsilon_, epsilon_, epsilon_);
  for (size_t i = 0; i < nodes_.size(); ++i) {
    aabb3 box;
    const Node& n = nodes_[i];
    for (uint32_t p = n.firstPolygon; p < n.firstPolygon + n.polygonCount; ++p)
      for (uint32_t v = 0; v < polygons_[p].vertexCount; ++v)
        box.Expand(vertices_[polygons_[p].firstVertex + v]);
    pieceBounds_[i] = box.IsEmpty() ? box : aabb3(box.min - pad, box.max + pad);
  }
}

BspTree BspTree::Build(std::span<const triangle3> triangles, const BspOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Builder b{
      options, triangles, {}, 0.0f, {}, {}, Random{uint64_t(options.seed) * 0x2545F4914F6CDD1Dull},
      {},      {},        {}};
  b.out.triangles.assign(triangles.begin(), triangles.end());
  b.planes.resize(triangles.size());
  aabb3 bounds;
  for (size_t i = 0; i < triangles.size(); ++i) {
    b.planes[i] = TrianglePlane(triangles[i]);
    if (!b.planes[i].IsValid()) {
      ++b.out.stats.degenerate;
      continue;
    }
    bounds.Expand(triangles[i].a).Expand(triangles[i].b).Expand(triangles[i].c);
  }
  // "On the plane": a part in 10^5 of the scene's size, and never below the rounding of a
  // distance computed at its largest coordinate (a few ulps of it).
  if (!bounds.IsEmpty()) {
    const point3 e = bounds.Extent();
    const float size = std::max({e.x, e.y, e.z});
    const float largest =
        std::max({std::abs(bounds.min.x), std::abs(bounds.min.y), std::abs(bounds.min.z),
                  std::abs(bounds.max.x), std::abs(bounds.max.y), std::abs(bounds.max.z)});
    const float ulp = std::nextafter(largest, std::numeric_limits<float>::infinity()) - largest;
    b.epsilon = std::max(1e-5f * size, 16.0f * ulp);
  }
  b.out.epsilon = b.epsilon;
  for (size_t i = 0; i < triangles.size(); ++i) {
    if (!b.planes[i].IsValid()) continue;
    b.work.push_back({uint32_t(b.pool.size()), 3, uint32_t(i)});
    b.pool.insert(b.pool.end(), {triangles[i].a, triangles[i].b, triangles[i].c});
  }
  b.out.stats.polygonsIn = b.work.size();
  b.out.stats.closed = IsClosed(triangles, b.planes);
  b.Run();
  BspStats& s = b.out.stats;
  s.nodes = b.out.nodes.size();
  s.polygonsOut = b.out.polygons.size();
  for (const Node& n : b.out.nodes) {
    s.emptyLeaves += n.front == kEmpty;
    s.solidLeaves += n.back == kSolid;
  }
  // Subtree bounds, children before parents (children have higher indices).
  for (size_t i = b.out.nodes.size(); i-- > 0;) {
    Node& n = b.out.nodes[i];
    aabb3 box;
    for (uint32_t p = n.firstPolygon; p < n.firstPolygon + n.polygonCount; ++p) {
      const Polygon& poly = b.out.polygons[p];
      for (uint32_t v = 0; v < poly.vertexCount; ++v)
        box.Expand(b.out.vertices[poly.firstVertex + v]);
    }
    if (n.front >= 0) box.Expand(b.out.nodes[size_t(n.front)].bounds);
    if (n.back >= 0) box.Expand(b.out.nodes[size_t(n.back)].bounds);
    n.bounds = box;
  }
  for (Node& n : b.out.nodes) {
    const point3 pad(b.epsilon, b.epsilon, b.epsilon);
    n.bounds = aabb3(n.bounds.min - pad, n.bounds.max + pad);
  }
  s.buildMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return BspTree(std::move(b.out));
}

BspTree BspTree::Build(const Scene& scene, const BspOptions& options) {
  std::vector<uint32_t> firsts;
  uint32_t first = 0;
  for (const Instance& inst : scene.instances) {
    firsts.push_back(first);
    if (inst.mesh >= 0 && size_t(inst.mesh) < scene.meshes.size())
      first += uint32_t(scene.meshes[size_t(inst.mesh)].TriangleCount());
  }
  const std::vector<triangle3> tris = scene.WorldTriangles();
  GIMBAL_CHECK(tris.size() < size_t(hit3::kNoId));
  BspTree tree = Build(tris, options);
  tree.instanceFirstTriangle_ = std::move(firsts);
  return tree;
}

BspTree::Source BspTree::SourceOf(uint32_t triangle) const {
  if (instanceFirstTriangle_.empty()) return {0, triangle};
  const auto it =
      std::upper_bound(instanceFirstTriangle_.begin(), instanceFirstTriangle_.end(), triangle);
  const size_t instance = size_t(it - instanceFirstTriangle_.begin()) - 1;
  return {uint32_t(instance), triangle - instanceFirstTriangle_[instance]};
}

}  // namespace gimbal
