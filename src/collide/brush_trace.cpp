// Swept spheres against convex brushes and patch triangles; see brush_trace.hpp.
//
// Each solid is a convex polytope P given by planes (P = every plane's back side), with its
// edges and corners. The sphere's centre c(t) = A + t D touches P when dist(c(t), P) = r, that
// is when it enters M, the Minkowski sum of P and the ball. M lies inside E, the polytope of
// the planes pushed out by r, so:
//   1. clip the line against E: it enters E at tEnter through plane k (or starts inside);
//   2. if it enters E at a point whose foot on plane k lies on P's face k, that is the contact;
//      otherwise the line can only meet M at an edge's cylinder or a corner's ball (entering M
//      through another face would mean crossing E's boundary a second time), and the contact is
//      the first root of those;
//   3. starting inside E: the exact (signed) distance from A to P tells start solid, a touch
//      at the start, or a start in one of E's corners outside M, where step 2's edges and
//      corners give the contact.
// A patch triangle is the same with five planes: its two faces and three upright sides, which
// enclose it with no thickness (their faces have no area, so only edges and corners remain).
#include "gimbal/collide/brush_trace.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "plane_band.hpp"
#include "sweep_finish.hpp"

namespace gimbal {
namespace {

struct d3 {
  double x = 0, y = 0, z = 0;
};
inline d3 operator+(d3 a, d3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline d3 operator-(d3 a, d3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline d3 operator*(d3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline double Dot(d3 a, d3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline d3 Cross(d3 a, d3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline d3 D3(const point3& p) { return {p.x, p.y, p.z}; }
inline point3 P3(d3 p) {
  return {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
}

struct DPlane {
  d3 n;
  double d = 0;  // n . p + d = 0
  double At(d3 p) const { return Dot(n, p) + d; }
};

// Feet on a face closer than this to the face's other planes count as on the face.
constexpr double kOnFace = 1e-6;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Half the side of the square each side's polygon starts from: past any level's extent.
constexpr double kHuge = 1 << 20;

struct Convex {
  uint32_t firstPlane, planeCount, firstEdge, edgeCount, firstCorner, cornerCount;
  d3 lo, hi;  // bounds of the corners
};

struct Contact {
  double t = kInf;
  d3 normal;
};

// The centre's first entry into a ball of radius r about v (A outside it), or kInf.
inline double BallEntry(d3 a, d3 dir, d3 v, double r) {
  const d3 m = a - v;
  const double qa = Dot(dir, dir), qb = Dot(m, dir), qc = Dot(m, m) - r * r;
  if (qa <= 0 || qb >= 0) return kInf;  // not moving, or moving away
  const double disc = qb * qb - qa * qc;
  if (disc < 0) return kInf;
  return (-qb - std::sqrt(disc)) / qa;
}

// The centre's first entry into the cylinder of radius r about the segment p0 p1, with the foot
// within the segment, or kInf.
inline double CylinderEntry(d3 a, d3 dir, d3 p0, d3 p1, double r) {
  const d3 e = p1 - p0, m = a - p0;
  const double ee = Dot(e, e);
  if (ee <= 0) return kInf;
  const double md = Dot(m, e), dd = Dot(dir, e);
  const double qa = Dot(dir, dir) - dd * dd / ee;
  const double qb = Dot(m, dir) - md * dd / ee;
  const double qc = Dot(m, m) - md * md / ee - r * r;
  if (qa <= 1e-12 * Dot(dir, dir) || qb >= 0) return kInf;  // parallel, or moving away
  const double disc = qb * qb - qa * qc;
  if (disc < 0) return kInf;
  const double t = (-qb - std::sqrt(disc)) / qa;
  const double s = (md + t * dd) / ee;
  return s >= 0 && s <= 1 ? t : kInf;
}

struct Node {  // patch triangles' bounding-volume tree
  d3 lo, hi;
  uint32_t first, count;  // count 0: children at `first` and first + 1
};

}  // namespace

struct BrushTracer::Impl {
  std::vector<DPlane> planes;
  std::vector<std::array<d3, 2>> edges;
  std::vector<d3> corners;
  std::vector<std::vector<d3>> faces;  // face polygons, for Triangles()
  std::vector<Convex> convexes;        // solid brushes first, then patch triangles
  std::vector<int32_t> brushConvex;    // BrushWorld brush -> convex, -1 for none
  uint32_t patchFirst = 0;
  std::vector<Node> patchTree;
  std::vector<BrushNode> nodes;
  std::vector<DPlane> nodePlanes;
  std::vector<BrushLeaf> leaves;
  std::vector<uint32_t> leafBrushes;
  TracerStats stats;

  // Builds a convex from planes (already in `planes` from `firstPlane`); false if it has no
  // face of any area (an empty or flat brush).
  bool AddConvex(uint32_t firstPlane, bool keepFaces) {
    Convex c{firstPlane,
             static_cast<uint32_t>(planes.size()) - firstPlane,
             static_cast<uint32_t>(edges.size()),
             0,
             static_cast<uint32_t>(corners.size()),
             0,
             {kInf, kInf, kInf},
             {-kInf, -kInf, -kInf}};
    auto cornerOf = [&](d3 p) {
      for (uint32_t i = c.firstCorner; i < corners.size(); ++i) {
        const d3 q = corners[i] - p;
        if (Dot(q, q) < 1e-8) return i;
      }
      corners.push_back(p);
      return static_cast<uint32_t>(corners.size() - 1);
    };
    std::vector<std::pair<uint32_t, uint32_t>> edgeIds;
    std::vector<d3> poly, next;
    bool any = false;
    for (uint32_t i = 0; i < c.planeCount; ++i) {
      const DPlane& p = planes[firstPlane + i];
      // A square on the plane, then clipped to every other plane's back.
      const d3 n = p.n;
      const d3 helper = std::fabs(n.x) < 0.6 ? d3{1, 0, 0} : d3{0, 1, 0};
      d3 u = Cross(n, helper);
      u = u * (1.0 / std::sqrt(Dot(u, u)));
      const d3 v = Cross(n, u);
      const d3 o = n * (-p.d);
      poly = {o + (u + v) * kHuge, o + (u - v) * kHuge, o - (u + v) * kHuge, o - (u - v) * kHuge};
      for (uint32_t j = 0; j < c.planeCount && !poly.empty(); ++j) {
        if (j == i) continue;
        const DPlane& q = planes[firstPlane + j];
        if (std::fabs(Dot(q.n, n)) > 1 - 1e-12) {
          // Parallel: the whole plane is behind q (a thin slab's other face) or none of it is.
          if (q.At(o) > 1e-9) poly.clear();
          continue;
        }
        next.clear();
        for (size_t k = 0; k < poly.size(); ++k) {
          const d3 a = poly[k], b = poly[(k + 1) % poly.size()];
          const double da = q.At(a), db = q.At(b);
          if (da <= 0) next.push_back(a);
          if ((da < 0 && db > 0) || (da > 0 && db < 0))
            next.push_back(a + (b - a) * (da / (da - db)));
        }
        poly.swap(next);
      }
      if (poly.size() < 3) continue;
      d3 area{};
      for (size_t k = 1; k + 1 < poly.size(); ++k)
        area = area + Cross(poly[k] - poly[0], poly[k + 1] - poly[0]);
      if (Dot(area, area) < 1e-12) continue;  // a bevel or a duplicate touching an edge only
      any = true;
      std::vector<uint32_t> ids;
      for (const d3& q : poly) {
        const uint32_t id = cornerOf(q);
        if (ids.empty() || ids.back() != id) ids.push_back(id);
      }
      while (ids.size() > 1 && ids.back() == ids.front()) ids.pop_back();
      for (size_t k = 0; k < ids.size(); ++k) {
        uint32_t a = ids[k], b = ids[(k + 1) % ids.size()];
        if (a == b) continue;
        if (a > b) std::swap(a, b);
        if (std::find(edgeIds.begin(), edgeIds.end(), std::make_pair(a, b)) == edgeIds.end())
          edgeIds.emplace_back(a, b);
      }
      if (keepFaces) faces.push_back(poly);
    }
    if (!any) {
      corners.resize(c.firstCorner);
      planes.resize(firstPlane);
      return false;
    }
    for (const auto& [a, b] : edgeIds) edges.push_back({corners[a], corners[b]});
    c.edgeCount = static_cast<uint32_t>(edges.size()) - c.firstEdge;
    c.cornerCount = static_cast<uint32_t>(corners.size()) - c.firstCorner;
    for (uint32_t i = c.firstCorner; i < corners.size(); ++i) {
      c.lo = {std::min(c.lo.x, corners[i].x), std::min(c.lo.y, corners[i].y),
              std::min(c.lo.z, corners[i].z)};
      c.hi = {std::max(c.hi.x, corners[i].x), std::max(c.hi.y, corners[i].y),
              std::max(c.hi.z, corners[i].z)};
    }
    convexes.push_back(c);
    return true;
  }

  // Signed distance from p to the convex (negative inside) and the way out nearest p.
  std::pair<double, d3> SignedDistance(const Convex& c, d3 p) const {
    double worst = -kInf;
    uint32_t worstPlane = c.firstPlane;
    for (uint32_t i = c.firstPlane; i < c.firstPlane + c.planeCount; ++i) {
      const double s = planes[i].At(p);
      if (s > worst) worst = s, worstPlane = i;
    }
    if (worst <= 0) return {worst, planes[worstPlane].n};
    double best = kInf;
    d3 out;
    auto consider = [&](d3 foot) {
      const d3 v = p - foot;
      const double d2 = Dot(v, v);
      if (d2 < best) best = d2, out = v;
    };
    for (uint32_t i = c.firstPlane; i < c.firstPlane + c.planeCount; ++i) {
      const double s = planes[i].At(p);
      if (s <= 0) continue;
      const d3 foot = p - planes[i].n * s;
      bool on = true;
      for (uint32_t j = c.firstPlane; j < c.firstPlane + c.planeCount && on; ++j)
        on = j == i || planes[j].At(foot) <= kOnFace;
      if (on) consider(foot);
    }
    for (uint32_t i = c.firstEdge; i < c.firstEdge + c.edgeCount; ++i) {
      const d3 a = edges[i][0], e = edges[i][1] - edges[i][0];
      const double s = std::clamp(Dot(p - a, e) / Dot(e, e), 0.0, 1.0);
      consider(a + e * s);
    }
    for (uint32_t i = c.firstCorner; i < c.firstCorner + c.cornerCount; ++i) consider(corners[i]);
    const double dist = std::sqrt(best);
    return {dist, dist > 0 ? out * (1.0 / dist) : planes[worstPlane].n};
  }

  // The first entry of the line a + t dir (t in [0, limit]) into the edges' cylinders and the
  // corners' balls.
  Contact EdgesAndCorners(const Convex& c, d3 a, d3 dir, double r, double limit) const {
    Contact best;
    best.t = limit;
    bool found = false;
    auto take = [&](double t, d3 foot) {
      if (t >= 0 && t <= best.t) {
        best.t = t;
        best.normal = (a + dir * t - foot) * (1.0 / r);
        found = true;
      }
    };
    for (uint32_t i = c.firstEdge; i < c.firstEdge + c.edgeCount; ++i) {
      const d3 p0 = edges[i][0], p1 = edges[i][1];
      const double t = CylinderEntry(a, dir, p0, p1, r);
      if (t == kInf) continue;
      const d3 e = p1 - p0;
      const double s = Dot(a + dir * t - p0, e) / Dot(e, e);
      take(t, p0 + e * s);
    }
    for (uint32_t i = c.firstCorner; i < c.firstCorner + c.cornerCount; ++i)
      take(BallEntry(a, dir, corners[i], r), corners[i]);
    if (!found) best.t = kInf;
    return best;
  }

  // The contact of the sweep with one convex before `limit`, or t = kInf; sets `solid` when the
  // start is in solid.
  Contact Test(const Convex& c, d3 a, d3 dir, double r, double limit, bool& solid) const {
    double tEnter = -kInf, tExit = kInf;
    uint32_t k = 0;
    for (uint32_t i = c.firstPlane; i < c.firstPlane + c.planeCount; ++i) {
      const DPlane& p = planes[i];
      const double dist = p.At(a) - r, den = Dot(p.n, dir);
      if (den == 0) {
        if (dist > 0) return {};
        continue;
      }
      const double t = -dist / den;
      if (den < 0) {
        if (t > tEnter) tEnter = t, k = i;
      } else if (t < tExit) {
        tExit = t;
      }
      if (tEnter > tExit || tEnter > limit || tExit < 0) return {};
    }
    if (tEnter >= 0) {  // the start is outside E
      const DPlane& p = planes[k];
      if (r == 0) return {tEnter, p.n};
      const d3 foot = a + dir * tEnter - p.n * r;
      bool on = true;
      for (uint32_t j = c.firstPlane; j < c.firstPlane + c.planeCount && on; ++j)
        on = j == k || planes[j].At(foot) <= kOnFace;
      if (on) return {tEnter, p.n};
      return EdgesAndCorners(c, a, dir, r, limit);
    }
    const auto [s0, out] = SignedDistance(c, a);
    if (s0 < r - kSweepSkin) {
      solid = true;
      return {0.0, out};
    }
    if (s0 <= r) {  // touching at the start: a contact if moving in
      if (Dot(out, dir) < 0) return {0.0, out};
      return {};
    }
    return r > 0 ? EdgesAndCorners(c, a, dir, r, limit) : Contact{};
  }

  static bool Overlaps(const Convex& c, d3 lo, d3 hi) {
    return c.lo.x <= hi.x && c.hi.x >= lo.x && c.lo.y <= hi.y && c.hi.y >= lo.y && c.lo.z <= hi.z &&
           c.hi.z >= lo.z;
  }

  void BuildPatchTree() {
    const uint32_t n = static_cast<uint32_t>(convexes.size()) - patchFirst;
    if (n == 0) return;
    std::vector<uint32_t> order(n);
    for (uint32_t i = 0; i < n; ++i) order[i] = patchFirst + i;
    patchTree.push_back({{}, {}, 0, n});
    std::vector<uint32_t> todo = {0};
    while (!todo.empty()) {
      const uint32_t at = todo.back();
      todo.pop_back();
      Node node = patchTree[at];
      node.lo = {kInf, kInf, kInf};
      node.hi = {-kInf, -kInf, -kInf};
      for (uint32_t i = node.first; i < node.first + node.count; ++i) {
        const Convex& c = convexes[order[i]];
        node.lo = {std::min(node.lo.x, c.lo.x), std::min(node.lo.y, c.lo.y),
                   std::min(node.lo.z, c.lo.z)};
        node.hi = {std::max(node.hi.x, c.hi.x), std::max(node.hi.y, c.hi.y),
                   std::max(node.hi.z, c.hi.z)};
      }
      if (node.count > 4) {  // split at the median of the longest axis
        const d3 ext = node.hi - node.lo;
        const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : ext.y >= ext.z ? 1 : 2;
        auto key = [&](uint32_t id) {
          const Convex& c = convexes[id];
          return axis == 0 ? c.lo.x + c.hi.x : axis == 1 ? c.lo.y + c.hi.y : c.lo.z + c.hi.z;
        };
        auto first = order.begin() + node.first, last = first + node.count;
        const uint32_t half = node.count / 2;
        std::nth_element(first, first + half, last,
                         [&](uint32_t x, uint32_t y) { return key(x) < key(y); });
        const uint32_t child = static_cast<uint32_t>(patchTree.size());
        patchTree.push_back({{}, {}, node.first, half});
        patchTree.push_back({{}, {}, node.first + half, node.count - half});
        node.first = child;
        node.count = 0;
        todo.push_back(child);
        todo.push_back(child + 1);
      }
      patchTree[at] = node;
    }
    // Leaves hold ranges of `order`: store the convexes in that order.
    std::vector<Convex> sorted(n);
    for (uint32_t i = 0; i < n; ++i) sorted[i] = convexes[order[i]];
    std::copy(sorted.begin(), sorted.end(), convexes.begin() + patchFirst);
    for (Node& node : patchTree)
      if (node.count > 0) node.first += patchFirst;
  }
};

namespace {

struct Scratch {
  std::vector<uint32_t> stamp;
  uint32_t mark = 0;
  struct Item {
    int32_t node;
    double t0, t1;
  };
  std::vector<Item> stack;
  std::vector<uint32_t> tree;
};

Scratch& ThreadScratch(size_t convexes) {
  thread_local Scratch s;
  if (s.stamp.size() < convexes) s.stamp.resize(convexes, s.mark);
  if (++s.mark == 0) {
    std::fill(s.stamp.begin(), s.stamp.end(), 0u);
    s.mark = 1;
  }
  return s;
}

// Float normals are unit to about 1e-7: made unit in double, so that distances are exact.
DPlane ToD(const plane3& p) {
  const d3 n = D3(p.n);
  const double len = std::sqrt(Dot(n, n));
  return len > 0 ? DPlane{n * (1.0 / len), p.d / len} : DPlane{n, p.d};
}

}  // namespace

BrushTracer::BrushTracer(const Scene& scene, CollideWorld world) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  const BrushWorld& w = scene.collision;
  m.brushConvex.assign(w.brushes.size(), -1);
  for (size_t b = 0; b < w.brushes.size(); ++b) {
    const Brush& brush = w.brushes[b];
    if ((brush.contents & kContentsMoveSolid) == 0 || brush.sideCount == 0) continue;
    const uint32_t first = static_cast<uint32_t>(m.planes.size());
    for (uint32_t s = brush.firstSide; s < brush.firstSide + brush.sideCount; ++s) {
      const DPlane p = ToD(w.planes[w.sides[s].plane]);
      bool dup = false;
      for (uint32_t i = first; i < m.planes.size() && !dup; ++i)
        dup = Dot(m.planes[i].n - p.n, m.planes[i].n - p.n) < 1e-12 &&
              std::fabs(m.planes[i].d - p.d) < 1e-9;
      if (!dup) m.planes.push_back(p);
    }
    if (m.AddConvex(first, true)) m.brushConvex[b] = static_cast<int32_t>(m.convexes.size() - 1);
  }
  m.stats.solidBrushes = m.convexes.size();
  m.patchFirst = static_cast<uint32_t>(m.convexes.size());
  if (world == CollideWorld::All && w.patchMesh >= 0 &&
      static_cast<size_t>(w.patchMesh) < scene.meshes.size()) {
    const std::vector<point3>& pos = scene.meshes[static_cast<size_t>(w.patchMesh)].positions;
    for (size_t i = 0; i + 2 < w.patchIndices.size(); i += 3) {
      if (w.patchIndices[i] >= pos.size() || w.patchIndices[i + 1] >= pos.size() ||
          w.patchIndices[i + 2] >= pos.size())
        continue;
      const d3 a = D3(pos[w.patchIndices[i]]), b = D3(pos[w.patchIndices[i + 1]]),
               c = D3(pos[w.patchIndices[i + 2]]);
      d3 n = Cross(b - a, c - a);
      const double len = std::sqrt(Dot(n, n));
      if (!(len > 1e-9)) continue;
      n = n * (1.0 / len);
      const uint32_t first = static_cast<uint32_t>(m.planes.size());
      m.planes.push_back({n, -Dot(n, a)});
      m.planes.push_back({n * -1.0, Dot(n, a)});
      const d3 v[3] = {a, b, c};
      for (int k = 0; k < 3; ++k) {
        // Upright sides facing away from the triangle's inside.
        d3 s = Cross(v[(k + 1) % 3] - v[k], n);
        s = s * (1.0 / std::sqrt(Dot(s, s)));
        if (Dot(s, v[(k + 2) % 3] - v[k]) > 0) s = s * -1.0;
        m.planes.push_back({s, -Dot(s, v[k])});
      }
      m.AddConvex(first, false);
      if (m.convexes.size() > m.patchFirst + m.stats.patchTriangles) {
        // Triangles() lists the patch as its one polygon.
        m.faces.push_back({a, b, c});
        ++m.stats.patchTriangles;
      }
    }
    m.BuildPatchTree();
  }
  m.stats.edges = m.edges.size();
  m.stats.corners = m.corners.size();
  m.nodes = w.nodes;
  m.nodePlanes.reserve(w.nodes.size());
  for (const BrushNode& n : w.nodes) m.nodePlanes.push_back(ToD(w.planes[n.plane]));
  m.leaves = w.leaves;
  m.leafBrushes = w.leafBrushes;
}

BrushTracer::~BrushTracer() = default;
BrushTracer::BrushTracer(BrushTracer&&) noexcept = default;
BrushTracer& BrushTracer::operator=(BrushTracer&&) noexcept = default;

const TracerStats& BrushTracer::Stats() const { return impl_->stats; }

std::vector<std::array<point3, 3>> BrushTracer::Triangles() const {
  std::vector<std::array<point3, 3>> out;
  for (const std::vector<d3>& f : impl_->faces) {
    // Brush polygons wind counter-clockwise about their outward normal; a front face is
    // clockwise seen from outside, so the fan goes the other way.
    for (size_t k = 1; k + 1 < f.size(); ++k) out.push_back({P3(f[0]), P3(f[k + 1]), P3(f[k])});
  }
  return out;
}

SweepHit BrushTracer::Sweep(const point3& from, const point3& to, float radius) const {
  const Impl& m = *impl_;
  SweepHit out;
  out.point = to;
  if (!IsFinite(from) || !IsFinite(to)) {
    out.point = from;
    return out;
  }
  const double r = std::isfinite(radius) && radius > 0 ? radius : 0.0;
  const d3 a = D3(from), dir = D3(to) - a;
  const d3 lo = {std::min(a.x, a.x + dir.x) - r - 0.01, std::min(a.y, a.y + dir.y) - r - 0.01,
                 std::min(a.z, a.z + dir.z) - r - 0.01};
  const d3 hi = {std::max(a.x, a.x + dir.x) + r + 0.01, std::max(a.y, a.y + dir.y) + r + 0.01,
                 std::max(a.z, a.z + dir.z) + r + 0.01};
  Scratch& s = ThreadScratch(m.convexes.size());
  Contact best;
  best.t = kInf;
  bool solid = false;
  auto test = [&](uint32_t ci) {
    if (s.stamp[ci] == s.mark) return;
    s.stamp[ci] = s.mark;
    const Convex& c = m.convexes[ci];
    if (!Impl::Overlaps(c, lo, hi)) return;
    const Contact h = m.Test(c, a, dir, r, std::min(1.0, best.t), solid);
    if (solid) {
      best = h;
      return;
    }
    if (h.t < best.t) best = h;
  };

  // The brushes: the leaves the swept sphere passes within r (and a margin) of, nearest first.
  const double off = r + 0.125;
  s.stack.clear();
  if (!m.nodes.empty()) {
    s.stack.push_back({0, 0.0, 1.0});
  } else if (!m.leaves.empty()) {
    s.stack.push_back({-1, 0.0, 1.0});
  }
  while (!s.stack.empty() && !solid) {
    const Scratch::Item item = s.stack.back();
    s.stack.pop_back();
    if (item.t0 > best.t) continue;
    if (item.node < 0) {
      const BrushLeaf& leaf = m.leaves[static_cast<size_t>(-(item.node + 1))];
      for (uint32_t i = leaf.firstLeafBrush; i < leaf.firstLeafBrush + leaf.leafBrushCount; ++i) {
        const int32_t ci = m.brushConvex[m.leafBrushes[i]];
        if (ci >= 0) test(static_cast<uint32_t>(ci));
        if (solid) break;
      }
      continue;
    }
    const BrushNode& node = m.nodes[static_cast<size_t>(item.node)];
    const DPlane& p = m.nodePlanes[static_cast<size_t>(item.node)];
    const double gA = p.At(a), gD = Dot(p.n, dir);
    const detail::PlaneBand band(gA, gD, off, item.t0, item.t1);
    const double f0 = band.f0, f1 = band.f1, b0 = band.b0, b1 = band.b1;
    const bool front = band.Front(), back = band.Back();
    // Push the later one first so that the earlier pops first.
    if (front && back && f0 < b0) {
      s.stack.push_back({node.children[1], b0, b1});
      s.stack.push_back({node.children[0], f0, f1});
    } else {
      if (front) s.stack.push_back({node.children[0], f0, f1});
      if (back) s.stack.push_back({node.children[1], b0, b1});
    }
  }

  // The patches: the tree's boxes the swept sphere passes through.
  if (!solid && !m.patchTree.empty()) {
    s.tree.clear();
    s.tree.push_back(0);
    while (!s.tree.empty() && !solid) {
      const Node& node = m.patchTree[s.tree.back()];
      s.tree.pop_back();
      // The segment against the box pushed out by r (slabs).
      double t0 = 0, t1 = std::min(1.0, best.t);
      const double ao[3] = {a.x, a.y, a.z}, dd[3] = {dir.x, dir.y, dir.z};
      const double nl[3] = {node.lo.x, node.lo.y, node.lo.z},
                   nh[3] = {node.hi.x, node.hi.y, node.hi.z};
      for (int k = 0; k < 3 && t0 <= t1; ++k) {
        const double l = nl[k] - r - 0.01, h = nh[k] + r + 0.01;
        if (dd[k] == 0) {
          if (ao[k] < l || ao[k] > h) t0 = kInf;
          continue;
        }
        double ta = (l - ao[k]) / dd[k], tb = (h - ao[k]) / dd[k];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      if (t0 > t1) continue;
      if (node.count == 0) {
        s.tree.push_back(node.first);
        s.tree.push_back(node.first + 1);
        continue;
      }
      for (uint32_t i = node.first; i < node.first + node.count && !solid; ++i) test(i);
    }
  }

  if (solid) {
    out.hit = out.startSolid = true;
    out.fraction = 0.0f;
    out.touchFraction = 0.0;
    out.point = from;
    out.normal = P3(best.normal);
    return out;
  }
  if (best.t > 1.0) return out;
  const double av[3] = {a.x, a.y, a.z}, dv[3] = {dir.x, dir.y, dir.z},
               nv[3] = {best.normal.x, best.normal.y, best.normal.z};
  detail::FinishSweep(out, from, av, dv, best.t, nv);
  return out;
}

SlideStep SlideMove(const SphereTracer& tracer, const point3& start, const point3& velocity,
                    float radius, float seconds, int maxBumps) {
  SlideStep out;
  out.end = start;
  out.velocity = velocity;
  d3 v = D3(velocity);
  const d3 original = v;
  double timeLeft = seconds;
  d3 planes[3];
  int planeCount = 0;
  for (int bump = 0; bump < maxBumps && timeLeft > 0; ++bump) {
    if (Dot(v, v) == 0) break;
    const point3 target = P3(D3(out.end) + v * timeLeft);
    const SweepHit h = tracer.Sweep(out.end, target, radius);
    if (h.startSolid) {
      out.startSolid = bump == 0;
      v = {};
      break;
    }
    out.end = h.point;
    if (!h.hit) break;
    out.hits.push_back(h.point);
    timeLeft -= timeLeft * h.fraction;
    const d3 n = D3(h.normal);
    if (planeCount == 3) {  // a third surface: stop
      v = {};
      break;
    }
    planes[planeCount++] = n;
    // The velocity loses its part into the new surface; if that sends it into an earlier one,
    // it keeps only its part along the two surfaces' crease; into yet another, it stops.
    v = v - n * Dot(v, n);
    for (int i = 0; i + 1 < planeCount; ++i) {
      if (Dot(v, planes[i]) >= 0) continue;
      d3 crease = Cross(planes[i], n);
      const double c2 = Dot(crease, crease);
      if (c2 < 1e-12) {  // the same surface again
        v = v - planes[i] * Dot(v, planes[i]);
        continue;
      }
      crease = crease * (1.0 / std::sqrt(c2));
      v = crease * Dot(crease, v);
      for (int j = 0; j < planeCount; ++j)
        if (j != i && j != planeCount - 1 && Dot(v, planes[j]) < 0) v = {};
      break;
    }
    // Never turned back against where it was going (no bouncing off a corner).
    if (Dot(v, original) <= 0) v = {};
  }
  out.velocity = P3(v);
  return out;
}

}  // namespace gimbal
