// CSG through solid BSP trees (csg.hpp): the operands' checks, their trees, the clipping
// passes, and the closing of the result (welding, T-junctions, folds, fans).
#include "gimbal/bsp/csg.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>

#include "gimbal/core/check.hpp"
#include "gimbal/math/aabb3.hpp"
#include "gimbal/math/plane3.hpp"
#include "random.hpp"

namespace gimbal {
namespace {

constexpr int32_t kEmpty = -1, kSolid = -2;

using Random = detail::SplitMix;

struct Dvec {
  double x = 0, y = 0, z = 0;
};
Dvec D(const point3& p) { return {p.x, p.y, p.z}; }
Dvec operator-(const Dvec& a, const Dvec& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Dvec Cross(const Dvec& a, const Dvec& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double Dot(const Dvec& a, const Dvec& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double Len(const Dvec& a) { return std::sqrt(Dot(a, a)); }

// A convex piece of a source triangle, with that triangle's plane (the candidate splitter, and
// the facing that decides which way a coplanar piece goes).
struct Piece {
  std::vector<point3> v;
  plane3 plane;
};

// The triangle's plane from its double-precision normal; invalid (n = 0) without area.
plane3 TrianglePlane(const triangle3& t) {
  const Dvec n = Cross(D(t.b) - D(t.a), D(t.c) - D(t.a));
  const double len = Len(n);
  if (!(len > 0.0) || !std::isfinite(len)) return {};
  const Dvec c{(double(t.a.x) + t.b.x + t.c.x) / 3.0, (double(t.a.y) + t.b.y + t.c.y) / 3.0,
               (double(t.a.z) + t.b.z + t.c.z) / 3.0};
  const point3 un(float(n.x / len), float(n.y / len), float(n.z / len));
  return {un, float(-Dot(n, c) / len)};
}

std::string Text(const point3& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", double(p.x), double(p.y), double(p.z));
  return buf;
}

// Exact positions to ids (-0 and +0 alike).
struct PositionIds {
  struct Hash {
    size_t operator()(const point3& p) const {
      uint64_t h = 1469598103934665603ull;
      for (const float f : {p.x, p.y, p.z}) {
        uint32_t w;
        std::memcpy(&w, &f, 4);
        h = (h ^ w) * 1099511628211ull;
      }
      return size_t(h);
    }
  };
  std::unordered_map<point3, uint32_t, Hash> ids;
  std::vector<point3> points;
  uint32_t Id(point3 p) {
    p = {p.x + 0.0f, p.y + 0.0f, p.z + 0.0f};
    const auto [it, added] = ids.emplace(p, uint32_t(points.size()));
    if (added) points.push_back(p);
    return it->second;
  }
};

uint64_t EdgeKey(uint32_t a, uint32_t b) { return (uint64_t(a) << 32) | b; }

// Throws std::invalid_argument "NAME: ..." unless `tris` is a closed, consistently oriented
// mesh facing out. Returns the pieces with area, for the tree.
std::vector<Piece> CheckOperand(std::span<const triangle3> tris, const char* name) {
  const std::string who = std::string(name) + ": ";
  PositionIds ids;
  std::unordered_map<uint64_t, uint32_t> directed;
  directed.reserve(tris.size() * 3);
  std::vector<Piece> pieces;
  pieces.reserve(tris.size());
  double volume = 0.0;
  for (size_t i = 0; i < tris.size(); ++i) {
    const triangle3& t = tris[i];
    if (!IsFinite(t.a) || !IsFinite(t.b) || !IsFinite(t.c))
      throw std::invalid_argument(who + "triangle " + std::to_string(i) +
                                  " has a coordinate that is not finite");
    const std::array<uint32_t, 3> v = {ids.Id(t.a), ids.Id(t.b), ids.Id(t.c)};
    if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0]) continue;  // repeats a corner: no edges
    for (int e = 0; e < 3; ++e) ++directed[EdgeKey(v[size_t(e)], v[size_t((e + 1) % 3)])];
    volume += Dot(D(t.a), Cross(D(t.b), D(t.c))) / 6.0;
    const plane3 plane = TrianglePlane(t);
    if (plane.IsValid()) pieces.push_back({{t.a, t.b, t.c}, plane});
  }
  if (pieces.empty()) throw std::invalid_argument(who + "no triangle with area");
  // Report the first bad edge in a fixed order (the smallest key), so messages are stable.
  uint64_t badKey = 0;
  std::string bad;
  for (const auto& [key, count] : directed) {
    const uint32_t a = uint32_t(key >> 32), b = uint32_t(key);
    const auto back = directed.find(EdgeKey(b, a));
    const uint32_t reverse = back == directed.end() ? 0 : back->second;
    std::string problem;
    if (count + reverse == 1)
      problem = "shared by 1 triangle";
    else if (count + reverse > 2)
      problem = "shared by " + std::to_string(count + reverse) + " triangles";
    else if (count == 2)
      problem = "used twice in the same direction (inconsistent orientation)";
    if (!problem.empty() && (bad.empty() || key < badKey)) {
      badKey = key;
      bad = "not closed: edge " + Text(ids.points[a]) + "-" + Text(ids.points[b]) + " " + problem;
    }
  }
  if (!bad.empty()) throw std::invalid_argument(who + bad);
  if (!(volume > 0.0))
    throw std::invalid_argument(who + "inside out: its signed volume is not positive");
  return pieces;
}

// A solid BSP tree: back leaves solid, front leaves empty.
struct Tree {
  struct Node {
    plane3 plane;
    int32_t front = kEmpty, back = kSolid;
  };
  std::vector<Node> nodes;
  size_t depth = 0;
};

constexpr size_t kCandidates = 12, kSample = 128;
constexpr float kSplitWeight = 8.0f;

struct Choice {
  plane3 plane;
  bool axis = false;
};

float Cost(const plane3& plane, const std::vector<Piece>& set, const std::vector<size_t>& sample,
           float eps) {
  size_t front = 0, back = 0, spanning = 0;
  for (const size_t i : sample) {
    switch (plane.Classify(set[i].v, eps)) {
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
  }
  return kSplitWeight * float(spanning) + std::abs(float(front) - float(back));
}

// The best of a few polygon planes, and an axis plane through the middle of the sampled
// centroids, between two of them at least 2 eps apart so that no sampled piece lies in it.
void Choose(const std::vector<Piece>& set, float eps, Random& random, Choice& polygon,
            std::optional<plane3>& axisPlane) {
  const size_t n = set.size();
  std::vector<size_t> sample;
  if (n <= kSample) {
    for (size_t i = 0; i < n; ++i) sample.push_back(i);
  } else {
    for (size_t i = 0; i < kSample; ++i) sample.push_back(random.Below(n));
  }
  float best = std::numeric_limits<float>::infinity();
  const size_t candidates = std::min(n, kCandidates);
  for (size_t c = 0; c < candidates; ++c) {
    const size_t i = n <= kCandidates ? c : random.Below(n);
    const float cost = Cost(set[i].plane, set, sample, eps);
    if (cost < best) {
      best = cost;
      polygon = {set[i].plane, false};
    }
  }
  axisPlane.reset();
  aabb3 box;
  std::vector<point3> centres;
  for (const size_t i : sample) {
    point3 c;
    for (const point3& p : set[i].v) c += p;
    centres.push_back(c / float(set[i].v.size()));
  }
  box = aabb3::FromPoints(centres);
  const point3 extent = box.Extent();
  const int axis =
      extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
  if (!(extent[axis] > 4.0f * eps)) return;
  std::vector<float> values;
  for (const point3& c : centres) values.push_back(c[axis]);
  std::sort(values.begin(), values.end());
  const size_t mid = values.size() / 2;
  for (size_t k = mid; k + 1 < values.size(); ++k) {
    if (values[k + 1] - values[k] > 2.0f * eps) {
      point3 normal;
      normal[axis] = 1.0f;
      const float at = 0.5f * (values[k] + values[k + 1]);
      const plane3 plane(normal, -at);
      if (Cost(plane, set, sample, eps) < 0.5f * best) axisPlane = plane;
      return;
    }
  }
}

// Splits `set` by `plane`. Pieces in the plane are dropped (a polygon plane's own), or, for an
// axis plane, make the split fail (returns false): such a plane must hold no piece.
bool Partition(const std::vector<Piece>& set, const plane3& plane, bool axis, float eps,
               std::vector<Piece>& front, std::vector<Piece>& back) {
  front.clear();
  back.clear();
  std::vector<point3> f, b;
  for (const Piece& p : set) {
    const PlaneSide side = plane.Split(p.v, f, b, eps);
    if (side == PlaneSide::Coplanar) {
      if (axis) return false;
      continue;
    }
    if (!f.empty()) front.push_back({f, p.plane});
    if (!b.empty()) back.push_back({b, p.plane});
  }
  return true;
}

Tree BuildTree(std::vector<Piece> pieces, float eps, uint64_t seed) {
  Tree tree;
  Random random{seed};
  struct Task {
    int32_t node;
    size_t depth;
    std::vector<Piece> set;
  };
  std::vector<Task> stack;
  tree.nodes.emplace_back();
  stack.push_back({0, 1, std::move(pieces)});
  std::vector<Piece> front, back;
  while (!stack.empty()) {
    Task task = std::move(stack.back());
    stack.pop_back();
    tree.depth = std::max(tree.depth, task.depth);
    Choice polygon;
    std::optional<plane3> axis;
    Choose(task.set, eps, random, polygon, axis);
    bool done = false;
    plane3 plane = polygon.plane;
    if (axis && Partition(task.set, *axis, true, eps, front, back)) {
      // An axis node has pieces on both sides, fewer than its own on each: never a leaf child,
      // and the recursion shrinks.
      const size_t n = task.set.size();
      done = !front.empty() && !back.empty() && front.size() < n && back.size() < n;
      if (done) plane = *axis;
    }
    if (!done) Partition(task.set, polygon.plane, false, eps, front, back);
    task.set.clear();
    task.set.shrink_to_fit();
    tree.nodes[size_t(task.node)].plane = plane;
    if (!front.empty()) {
      const int32_t child = int32_t(tree.nodes.size());
      tree.nodes.emplace_back();
      tree.nodes[size_t(task.node)].front = child;
      stack.push_back({child, task.depth + 1, std::move(front)});
    }
    if (!back.empty()) {
      const int32_t child = int32_t(tree.nodes.size());
      tree.nodes.emplace_back();
      tree.nodes[size_t(task.node)].back = child;
      stack.push_back({child, task.depth + 1, std::move(back)});
    }
    front = {};
    back = {};
  }
  return tree;
}

// Pushes every piece down `tree`, cutting it where it spans a node's plane; appends to `out`
// the parts that end in a leaf of kind `keep` (kEmpty or kSolid). A part in a node's plane goes
// to the front when it faces the node's way and `sameToFront`, or faces the other way and not.
void Clip(const Tree& tree, const std::vector<Piece>& in, bool sameToFront, int32_t keep, float eps,
          std::vector<Piece>& out) {
  struct Item {
    Piece piece;
    int32_t node;
  };
  std::vector<Item> stack;
  std::vector<point3> f, b;
  for (const Piece& p : in) {
    stack.push_back({p, 0});
    while (!stack.empty()) {
      Item item = std::move(stack.back());
      stack.pop_back();
      const Tree::Node& node = tree.nodes[size_t(item.node)];
      const PlaneSide side = node.plane.Split(item.piece.v, f, b, eps);
      bool toFront = !f.empty(), toBack = !b.empty();
      if (side == PlaneSide::Coplanar) {
        const bool same = item.piece.plane.n * node.plane.n > 0.0f;
        toFront = same == sameToFront;
        toBack = !toFront;
        (toFront ? f : b) = item.piece.v;
      }
      const auto route = [&](std::vector<point3>& part, int32_t child) {
        if (child >= 0) {
          stack.push_back({{std::move(part), item.piece.plane}, child});
        } else if (child == keep) {
          out.push_back({std::move(part), item.piece.plane});
        }
        part = {};
      };
      if (toFront) route(f, node.front);
      if (toBack) route(b, node.back);
    }
  }
}

// Welding within eps: a hash of cells eps wide; a point joins the first earlier point within
// eps in its cell or the 26 around it.
struct CellKey {
  int64_t x, y, z;
  bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct CellHash {
  size_t operator()(const CellKey& k) const {
    uint64_t h = 1469598103934665603ull;
    for (const int64_t v : {k.x, k.y, k.z}) h = (h ^ uint64_t(v)) * 1099511628211ull;
    return size_t(h ^ (h >> 29));
  }
};
CellKey CellOf(const point3& p, double cell) {
  return {int64_t(std::floor(p.x / cell)), int64_t(std::floor(p.y / cell)),
          int64_t(std::floor(p.z / cell))};
}

struct Welder {
  double eps;
  std::unordered_map<CellKey, std::vector<uint32_t>, CellHash> grid;
  std::vector<point3> points;
  uint32_t Add(const point3& p) {
    const CellKey k = CellOf(p, eps);
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find({k.x + dx, k.y + dy, k.z + dz});
          if (it == grid.end()) continue;
          for (const uint32_t i : it->second) {
            const Dvec d = D(points[i]) - D(p);
            if (Dot(d, d) <= eps * eps) return i;
          }
        }
    const uint32_t id = uint32_t(points.size());
    points.push_back(p);
    grid[k].push_back(id);
    return id;
  }
};

// Removes repeats of a vertex next to itself (cyclically).
void DropRepeats(std::vector<uint32_t>& poly) {
  std::vector<uint32_t> out;
  for (const uint32_t v : poly)
    if (out.empty() || out.back() != v) out.push_back(v);
  while (out.size() > 1 && out.front() == out.back()) out.pop_back();
  poly = std::move(out);
}

// The welded vertices lying on edges, in a coarse grid; the edges' inserted vertices are
// computed once per undirected edge, from its smaller end, so both of its polygons get the same.
class EdgeSplitter {
 public:
  EdgeSplitter(const std::vector<point3>& points, double eps) : points_(points), eps_(eps) {
    const aabb3 box = aabb3::FromPoints(points);
    const point3 e = box.Extent();
    const double size = std::max({double(e.x), double(e.y), double(e.z)});
    cell_ = std::max(4.0 * eps, size / std::max(1.0, std::cbrt(double(points.size()))));
    for (uint32_t i = 0; i < points.size(); ++i) grid_[CellOf(points[i], cell_)].push_back(i);
  }

  // The vertices strictly inside edge a -> b, in order from a.
  const std::vector<uint32_t>& Inside(uint32_t a, uint32_t b) {
    const bool flip = b < a;
    const uint32_t lo = flip ? b : a, hi = flip ? a : b;
    auto [it, added] = cache_.try_emplace(EdgeKey(lo, hi));
    if (added) it->second = Find(lo, hi);
    if (!flip) return it->second;
    reversed_.assign(it->second.rbegin(), it->second.rend());
    return reversed_;
  }

 private:
  std::vector<uint32_t> Find(uint32_t a, uint32_t b) {
    const Dvec pa = D(points_[a]), ab = D(points_[b]) - pa;
    const double len2 = Dot(ab, ab), len = std::sqrt(len2);
    std::vector<std::pair<double, uint32_t>> found;
    const size_t steps = size_t(std::ceil(len / cell_)) + 1;
    for (size_t s = 0; s <= steps; ++s) {
      const double t = double(s) / double(steps);
      const point3 q(float(pa.x + ab.x * t), float(pa.y + ab.y * t), float(pa.z + ab.z * t));
      const CellKey k = CellOf(q, cell_);
      for (int64_t dx = -1; dx <= 1; ++dx)
        for (int64_t dy = -1; dy <= 1; ++dy)
          for (int64_t dz = -1; dz <= 1; ++dz) {
            const auto it = grid_.find({k.x + dx, k.y + dy, k.z + dz});
            if (it == grid_.end()) continue;
            for (const uint32_t i : it->second) {
              if (i == a || i == b) continue;
              const Dvec ap = D(points_[i]) - pa;
              const double u = Dot(ap, ab) / len2;
              if (!(u > 0.0 && u < 1.0)) continue;
              const Dvec off{ap.x - ab.x * u, ap.y - ab.y * u, ap.z - ab.z * u};
              if (Dot(off, off) > eps_ * eps_) continue;
              // Not within eps of an end along the edge either (welding keeps them apart).
              if (u * len <= eps_ || (1.0 - u) * len <= eps_) continue;
              found.emplace_back(u, i);
            }
          }
    }
    std::sort(found.begin(), found.end());
    std::vector<uint32_t> out;
    for (const auto& [u, i] : found)
      if (std::find(out.begin(), out.end(), i) == out.end()) out.push_back(i);
    return out;
  }

  const std::vector<point3>& points_;
  double eps_, cell_ = 1.0;
  std::unordered_map<CellKey, std::vector<uint32_t>, CellHash> grid_;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cache_;
  std::vector<uint32_t> reversed_;
};

// The smallest height of triangle (a, b, c): twice its area over its longest side.
double MinHeight(const point3& a, const point3& b, const point3& c) {
  const Dvec ab = D(b) - D(a), bc = D(c) - D(b), ca = D(a) - D(c);
  const double longest = std::max({Len(ab), Len(bc), Len(ca)});
  return longest > 0.0 ? Len(Cross(ab, D(c) - D(a))) / longest : 0.0;
}

// Cracks: where a piece of one operand meets the other's surface at a grazing angle, a vertex
// within eps of a plane is taken as on it, so the two seams can part by more than eps and leave
// a thin hole between them. Every small cycle of edges used once and never the other way (all
// of its vertices within `limit` of its first) is closed with the reversed cycle. Returns how
// many were.
size_t FillCracks(std::vector<std::vector<uint32_t>>& loops, const std::vector<point3>& points,
                  double limit) {
  std::unordered_map<uint64_t, uint32_t> directed;
  for (const auto& loop : loops)
    for (size_t i = 0; i < loop.size(); ++i)
      ++directed[EdgeKey(loop[i], loop[(i + 1) % loop.size()])];
  std::vector<std::pair<uint32_t, uint32_t>> open;
  for (const auto& [key, count] : directed) {
    const uint32_t a = uint32_t(key >> 32), b = uint32_t(key);
    if (directed.find(EdgeKey(b, a)) == directed.end())
      for (uint32_t c = 0; c < count; ++c) open.emplace_back(a, b);
  }
  if (open.empty()) return 0;
  std::sort(open.begin(), open.end());
  std::unordered_map<uint32_t, std::vector<uint32_t>> next;
  for (const auto& [a, b] : open) next[a].push_back(b);
  size_t filled = 0;
  for (const auto& [start, unused] : open) {
    (void)unused;
    auto& out = next[start];
    if (out.empty()) continue;  // taken by an earlier cycle
    std::vector<uint32_t> cycle = {start};
    uint32_t at = out.back();
    out.pop_back();
    bool closed = false;
    while (cycle.size() <= open.size()) {
      if (at == start) {
        closed = true;
        break;
      }
      cycle.push_back(at);
      auto& from = next[at];
      if (from.empty()) break;
      const uint32_t to = from.back();
      from.pop_back();
      at = to;
    }
    if (!closed || cycle.size() < 3) continue;
    bool small = true;
    for (const uint32_t v : cycle) {
      const Dvec d = D(points[v]) - D(points[start]);
      small = small && Dot(d, d) <= limit * limit;
    }
    if (!small) continue;
    std::reverse(cycle.begin(), cycle.end());
    loops.push_back(std::move(cycle));
    ++filled;
  }
  return filled;
}

// Welds, resolves T-junctions, drops folds and triangulates the kept pieces into `mesh`.
void Close(const std::vector<Piece>& pieces, float epsF, Mesh& mesh, CsgStats& stats) {
  const double eps = epsF;
  Welder welder{eps, {}, {}};
  std::vector<std::vector<uint32_t>> polys;
  polys.reserve(pieces.size());
  for (const Piece& p : pieces) {
    std::vector<uint32_t> poly;
    for (const point3& v : p.v) poly.push_back(welder.Add(v));
    DropRepeats(poly);
    if (poly.size() >= 3) polys.push_back(std::move(poly));
  }
  std::vector<point3>& points = welder.points;
  // Only the vertices that polygons still use may be inserted into edges.
  {
    std::vector<uint32_t> remap(points.size(), UINT32_MAX);
    std::vector<point3> used;
    for (auto& poly : polys)
      for (uint32_t& v : poly) {
        if (remap[v] == UINT32_MAX) {
          remap[v] = uint32_t(used.size());
          used.push_back(points[v]);
        }
        v = remap[v];
      }
    points = std::move(used);
  }
  stats.verticesWelded = points.size();

  // T-junctions: insert every vertex that lies on an edge, a few passes so that a vertex close
  // to a part of an edge made by an insertion is found too.
  for (int pass = 0; pass < 4; ++pass) {
    EdgeSplitter splitter(points, eps);
    size_t inserted = 0;
    for (auto& poly : polys) {
      std::vector<uint32_t> out;
      for (size_t i = 0; i < poly.size(); ++i) {
        const uint32_t a = poly[i], b = poly[(i + 1) % poly.size()];
        out.push_back(a);
        const std::vector<uint32_t>& mid = splitter.Inside(a, b);
        out.insert(out.end(), mid.begin(), mid.end());
        inserted += mid.size();
      }
      poly = std::move(out);
    }
    stats.tJunctions += inserted;
    if (inserted == 0) break;
  }

  // Folds: a polygon that visits a vertex twice is cut into its loops; two-vertex loops (a
  // sliver folded flat onto an edge) have no area and go.
  std::vector<std::vector<uint32_t>> loops, work;
  for (auto& poly : polys) {
    work.push_back(std::move(poly));
    while (!work.empty()) {
      std::vector<uint32_t> p = std::move(work.back());
      work.pop_back();
      DropRepeats(p);
      bool cut = false;
      for (size_t i = 0; i < p.size() && !cut; ++i)
        for (size_t j = i + 1; j < p.size() && !cut; ++j) {
          if (p[i] != p[j]) continue;
          std::vector<uint32_t> inner(p.begin() + ptrdiff_t(i), p.begin() + ptrdiff_t(j));
          std::vector<uint32_t> outer(p.begin(), p.begin() + ptrdiff_t(i));
          outer.insert(outer.end(), p.begin() + ptrdiff_t(j), p.end());
          work.push_back(std::move(inner));
          work.push_back(std::move(outer));
          cut = true;
        }
      if (cut) continue;
      if (p.size() < 3) {
        if (p.size() == 2) ++stats.foldsDropped;
        continue;
      }
      loops.push_back(std::move(p));
    }
  }

  stats.cracksFilled = FillCracks(loops, points, 100.0 * eps);

  // Fans: from the corner whose fan's thinnest triangle is the thickest, when that one is not
  // flat; else from the centroid.
  mesh.positions = points;
  mesh.indices.clear();
  for (const auto& loop : loops) {
    const size_t n = loop.size();
    size_t apex = 0;
    double bestHeight = -1.0;
    for (size_t s = 0; s < n; ++s) {
      double h = std::numeric_limits<double>::infinity();
      for (size_t i = 1; i + 1 < n && h > bestHeight; ++i)
        h = std::min(h, MinHeight(points[loop[s]], points[loop[(s + i) % n]],
                                  points[loop[(s + i + 1) % n]]));
      if (h > bestHeight) {
        bestHeight = h;
        apex = s;
      }
    }
    if (bestHeight >= 0.25 * eps || n == 3) {
      for (size_t i = 1; i + 1 < n; ++i)
        mesh.indices.insert(mesh.indices.end(),
                            {loop[apex], loop[(apex + i) % n], loop[(apex + i + 1) % n]});
      continue;
    }
    ++stats.centroidFans;
    double cx = 0, cy = 0, cz = 0;
    for (const uint32_t v : loop) {
      cx += points[v].x;
      cy += points[v].y;
      cz += points[v].z;
    }
    const uint32_t c = uint32_t(mesh.positions.size());
    mesh.positions.emplace_back(float(cx / double(n)), float(cy / double(n)),
                                float(cz / double(n)));
    for (size_t i = 0; i < n; ++i)
      mesh.indices.insert(mesh.indices.end(), {c, loop[i], loop[(i + 1) % n]});
  }

  // Closed: every directed edge once, and its reverse once.
  std::unordered_map<uint64_t, uint32_t> directed;
  for (size_t t = 0; t < mesh.indices.size(); t += 3)
    for (size_t e = 0; e < 3; ++e)
      ++directed[EdgeKey(mesh.indices[t + e], mesh.indices[t + (e + 1) % 3])];
  stats.closed = true;
  for (const auto& [key, count] : directed) {
    const auto back = directed.find(EdgeKey(uint32_t(key), uint32_t(key >> 32)));
    if (count != 1 || back == directed.end() || back->second != 1) {
      stats.closed = false;
      break;
    }
  }
  stats.triangles = mesh.indices.size() / 3;
}

float Ulp(float x) { return std::nextafter(x, std::numeric_limits<float>::infinity()) - x; }

}  // namespace

const char* ToString(CsgOperation op) {
  switch (op) {
    case CsgOperation::Union:
      return "union";
    case CsgOperation::Difference:
      return "difference";
    case CsgOperation::Intersection:
      return "intersection";
  }
  return "?";
}

Mesh Csg(std::span<const triangle3> a, std::span<const triangle3> b, CsgOperation op,
         CsgStats* statsOut) {
  const auto start = std::chrono::steady_clock::now();
  CsgStats stats;
  std::vector<Piece> piecesA = CheckOperand(a, "A");
  std::vector<Piece> piecesB = CheckOperand(b, "B");
  stats.trianglesA = piecesA.size();
  stats.trianglesB = piecesB.size();

  // The epsilon: relative to the size of both operands together, and never below the float
  // spacing of their largest coordinate.
  aabb3 box = aabb3::FromPoints(piecesA[0].v);
  float largest = 0.0f;
  for (const auto* set : {&piecesA, &piecesB})
    for (const Piece& p : *set)
      for (const point3& v : p.v) {
        box.Expand(v);
        largest = std::max({largest, std::abs(v.x), std::abs(v.y), std::abs(v.z)});
      }
  const point3 extent = box.Extent();
  const float size = std::max({extent.x, extent.y, extent.z});
  const float eps = std::max(1e-5f * size, 16.0f * Ulp(largest));
  // Cuts decide "on the plane" within a finer tolerance than welding: a piece that is not cut
  // because its vertices are within `cut` of a plane leaves its seam up to cut / sin(angle) off
  // the other operand's, which welding and the T-junction pass (within eps) then absorb down to
  // grazing angles of about 1/8 radian. (With eps for both, a sphere 48 x 24 against a box left
  // one crack for FillCracks; a sphere against itself turned 0.05 about y, 570 open edges
  // instead of 214.) It stays well above the rounding of split vertices.
  const float cut = std::max(eps / 8.0f, 4.0f * Ulp(largest));
  stats.epsilon = eps;

  const Tree treeA = BuildTree(piecesA, cut, 1);
  const Tree treeB = BuildTree(piecesB, cut, 2);
  stats.nodesA = treeA.nodes.size();
  stats.nodesB = treeB.nodes.size();
  stats.depthA = treeA.depth;
  stats.depthB = treeB.depth;

  // Rule "same to the front": outside or same -> empty, inside or opposite -> solid.
  // Rule "same to the back":  outside or opposite -> empty, inside or same -> solid.
  std::vector<Piece> kept, partB;
  switch (op) {
    case CsgOperation::Union:
      Clip(treeB, piecesA, true, kEmpty, cut, kept);   // A: outside or same
      Clip(treeA, piecesB, true, kEmpty, cut, partB);  // B: outside or same,
      Clip(treeA, partB, false, kEmpty, cut, kept);    //    then not same
      break;
    case CsgOperation::Intersection:
      Clip(treeB, piecesA, false, kSolid, cut, kept);  // A: inside or same
      Clip(treeA, piecesB, true, kSolid, cut, partB);  // B: inside or opposite,
      Clip(treeA, partB, false, kSolid, cut, kept);    //    then not opposite
      break;
    case CsgOperation::Difference: {
      Clip(treeB, piecesA, false, kEmpty, cut, kept);  // A: outside or opposite
      std::vector<Piece> inside;
      Clip(treeA, piecesB, true, kSolid, cut, partB);  // B: inside or opposite,
      Clip(treeA, partB, false, kSolid, cut, inside);  //    then not opposite; turned over
      for (Piece& p : inside) {
        std::reverse(p.v.begin(), p.v.end());
        p.plane = p.plane.Flipped();
        kept.push_back(std::move(p));
      }
      break;
    }
  }
  stats.piecesKept = kept.size();

  Mesh mesh;
  mesh.name = ToString(op);
  Close(kept, eps, mesh, stats);
  mesh.ranges.push_back({0, uint32_t(mesh.indices.size()), 0});
  stats.ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (statsOut) *statsOut = stats;
  return mesh;
}

Scene Csg(const Scene& a, const Scene& b, CsgOperation op, CsgStats* stats) {
  const std::vector<triangle3> ta = a.WorldTriangles(), tb = b.WorldTriangles();
  Scene scene;
  scene.meshes.push_back(Csg(ta, tb, op, stats));
  scene.materials.emplace_back();
  scene.materials.back().name = "csg";
  scene.instances.push_back({0, matrix4::Identity});
  return scene;
}

}  // namespace gimbal
