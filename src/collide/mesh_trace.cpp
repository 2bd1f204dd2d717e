// Swept spheres through a polygon BSP; see mesh_trace.hpp.
//
// The start first: the surface point nearest the centre (and, for a closed mesh, whether the
// centre is inside) gives the signed distance s0 to the solid, negative inside. Below
// radius - kSweepSkin the sphere starts in solid. Within the skin it is touching: moving in (the
// way out against the move) it stops at once; otherwise it may go, and the triangles it touches
// at the start do not hold it (a touched triangle stops it only if it moves into it, by that
// triangle's own normal).
//
// Then the walk: a node's triangles can be touched only at times when the centre is within
// radius of the node's plane (they lie in it), and a subtree's only while the centre is within
// radius of its box and of the half-space on the subtree's side of each ancestor's plane. Each
// stack entry carries that interval of t; every triangle is tested once, whole, by the exact
// sweep of primitives.hpp, and the earliest contact wins.
#include "gimbal/collide/mesh_trace.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "gimbal/collide/primitives.hpp"
#include "gimbal/math/bsphere3.hpp"
#include "plane_band.hpp"
#include "sweep_finish.hpp"

namespace gimbal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Scratch {
  std::vector<uint32_t> stamp;  // per triangle: the mark of the last sweep that tested it
  uint32_t mark = 0;
  struct Item {
    int32_t node;
    double t0, t1;
  };
  std::vector<Item> stack;
};

Scratch& ThreadScratch(size_t triangles) {
  thread_local Scratch s;
  if (s.stamp.size() < triangles) s.stamp.resize(triangles, s.mark);
  if (++s.mark == 0) {
    std::fill(s.stamp.begin(), s.stamp.end(), 0u);
    s.mark = 1;
  }
  return s;
}

double Dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

}  // namespace

MeshTracer::MeshTracer(BspTree tree) : tree_(std::move(tree)) {}

SweepHit MeshTracer::Sweep(const point3& from, const point3& to, float radius) const {
  SweepHit out;
  out.point = to;
  if (!IsFinite(from) || !IsFinite(to)) {
    out.point = from;
    return out;
  }
  if (tree_.Empty()) return out;
  const float rf = std::isfinite(radius) && radius > 0.0f ? radius : 0.0f;
  const double r = rf;
  const double a[3] = {from.x, from.y, from.z};
  const double d[3] = {double(to.x) - a[0], double(to.y) - a[1], double(to.z) - a[2]};
  const point3 move = to - from;

  // The start: the signed distance to the solid and the way out.
  const bool inside = Closed() && tree_.IsSolid(from);
  std::optional<SphereContact> near;
  if (inside) {
    near = tree_.Contact(bSphere3(from, rf));
  } else {
    near = tree_.Nearest(from, rf);
  }
  double bestT = kInf;
  double bestN[3] = {0, 0, 0};
  if (near) {
    const double v[3] = {a[0] - near->point.x, a[1] - near->point.y, a[2] - near->point.z};
    const double dist = std::sqrt(Dot3(v, v));
    const double s0 = inside ? -dist : dist;
    double n[3];
    if (dist > 0) {
      const double k = (inside ? -1.0 : 1.0) / dist;
      n[0] = v[0] * k, n[1] = v[1] * k, n[2] = v[2] * k;
    } else {
      const point3 f = tree_.Triangles()[near->triangle].Normal().Normalized();
      n[0] = f.x, n[1] = f.y, n[2] = f.z;
    }
    for (double& c : n) c += 0.0;  // no -0 in the output
    if (s0 < r - kSweepSkin) {
      out.hit = out.startSolid = true;
      out.fraction = 0.0f;
      out.touchFraction = 0.0;
      out.point = from;
      out.normal = {float(n[0]), float(n[1]), float(n[2])};
      return out;
    }
    if (s0 <= r && Dot3(n, d) < 0) {  // touching and moving in
      bestT = 0.0;
      std::copy(n, n + 3, bestN);
    }
  }

  // The triangles, through the tree.
  const auto nodes = tree_.Nodes();
  const auto refs = tree_.TriangleRefs();
  const auto tris = tree_.Triangles();
  Scratch& s = ThreadScratch(tris.size());
  const double off = r + 2.0 * double(tree_.Epsilon());
  // The sweep's box, for a quick test of each triangle's.
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::min(a[k], a[k] + d[k]) - off;
    hi[k] = std::max(a[k], a[k] + d[k]) + off;
  }
  const bSphere3 sphere(from, rf);
  auto test = [&](uint32_t id) {
    if (s.stamp[id] == s.mark) return;
    s.stamp[id] = s.mark;
    const triangle3& tri = tris[id];
    for (int k = 0; k < 3; ++k) {
      const double tl = std::min({tri.a[k], tri.b[k], tri.c[k]}),
                   th = std::max({tri.a[k], tri.b[k], tri.c[k]});
      if (tl > hi[k] || th < lo[k]) return;
    }
    const std::optional<SweepContact> h = gimbal::Sweep(sphere, move, tri);
    if (!h) return;
    const double n[3] = {h->normal.x, h->normal.y, h->normal.z};
    double t = h->t;
    if (h->startOverlap) {
      // Within the skin (the start check let it be): it holds the sphere only if the move goes
      // into it. A centre inside (a closed mesh's skin) sees the triangles from behind.
      if (inside || !(Dot3(n, d) < 0)) return;
      t = 0.0;
    } else if (inside) {
      // Leaving the solid through a triangle's back is no contact.
      const point3 f = tri.Normal();
      if (double(f.x) * n[0] + double(f.y) * n[1] + double(f.z) * n[2] < 0) return;
    }
    if (t < bestT) {
      bestT = t;
      std::copy(n, n + 3, bestN);
    }
  };

  s.stack.clear();
  s.stack.push_back({0, 0.0, 1.0});
  while (!s.stack.empty()) {
    const Scratch::Item item = s.stack.back();
    s.stack.pop_back();
    if (item.t0 > bestT) continue;
    const BspTree::Node& node = nodes[size_t(item.node)];
    // The part of [t0, t1] where the centre is within `off` of the subtree's box.
    double t0 = item.t0, t1 = std::min(item.t1, bestT);
    for (int k = 0; k < 3 && t0 <= t1; ++k) {
      const double l = double(node.bounds.min[k]) - off, h = double(node.bounds.max[k]) + off;
      if (d[k] == 0) {
        if (a[k] < l || a[k] > h) t0 = kInf;
        continue;
      }
      double ta = (l - a[k]) / d[k], tb = (h - a[k]) / d[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (t0 > t1) continue;
    // The node's own triangles where the centre is within `off` of both sides (PlaneBand).
    const double pn[3] = {node.plane.n.x, node.plane.n.y, node.plane.n.z};
    const double gA = Dot3(pn, a) + double(node.plane.d), gD = Dot3(pn, d);
    const detail::PlaneBand band(gA, gD, off, t0, t1);
    const double f0 = band.f0, f1 = band.f1, b0 = band.b0, b1 = band.b1;
    const bool front = band.Front(), back = band.Back();
    if (front && back && std::max(f0, b0) <= std::min(f1, b1)) {
      for (uint32_t i = node.firstTriangleRef; i < node.firstTriangleRef + node.triangleRefCount;
           ++i)
        test(refs[i]);
    }
    // Push the later side first so that the earlier pops first.
    const bool frontNode = front && node.front >= 0, backNode = back && node.back >= 0;
    if (frontNode && backNode && f0 < b0) {
      s.stack.push_back({node.back, b0, b1});
      s.stack.push_back({node.front, f0, f1});
    } else {
      if (frontNode) s.stack.push_back({node.front, f0, f1});
      if (backNode) s.stack.push_back({node.back, b0, b1});
    }
  }

  if (!(bestT <= 1.0)) return out;
  for (double& c : bestN) c += 0.0;  // no -0 in the output
  detail::FinishSweep(out, from, a, d, bestT, bestN);
  return out;
}

}  // namespace gimbal
