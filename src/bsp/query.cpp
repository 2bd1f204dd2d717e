// The BSP tree's queries: rays front to back with subtree boxes pruning, points, nearest
// surface points and spheres, painter's order. Every walk keeps its own stack.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "gimbal/bsp/bsp_tree.hpp"

namespace gimbal {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// The ray's per-query constants for the boxes' slab test.
struct Slabs {
  point3 origin, inv;
  explicit Slabs(const ray3& r)
      : origin(r.origin), inv(1.0f / r.dir.x, 1.0f / r.dir.y, 1.0f / r.dir.z) {}

  // Narrows [t0, t1] to the part inside `b`; false when nothing is left. A NaN bound (the
  // origin on a slab of a zero direction component) constrains nothing: the boxes carry a
  // margin of Epsilon(), so this only keeps more.
  bool Clip(const aabb3& b, float& t0, float& t1) const {
    Axis(b.min.x, b.max.x, origin.x, inv.x, t0, t1);
    Axis(b.min.y, b.max.y, origin.y, inv.y, t0, t1);
    Axis(b.min.z, b.max.z, origin.z, inv.z, t0, t1);
    return t0 <= t1;
  }

  // One slab, without branches: the selects compile to SSE min and max, and a NaN end point
  // leaves the bound it would set unchanged (every comparison with it is false).
  [[gnu::always_inline]] static void Axis(float min, float max, float o, float inv, float& t0,
                                          float& t1) {
    const float lo = (min - o) * inv, hi = (max - o) * inv;
    const float near = hi < lo ? hi : lo, far = hi < lo ? lo : hi;
    t0 = near > t0 ? near : t0;
    t1 = far < t1 ? far : t1;
  }
};

bool FiniteDir(const point3& d) {
  return std::isfinite(d.x) && std::isfinite(d.y) && std::isfinite(d.z) && d.MagSquared() > 0.0f;
}

// Squared distance from p to the box (0 inside).
float BoxDistance2(const aabb3& b, const point3& p) {
  float d2 = 0.0f;
  for (int a = 0; a < 3; ++a) {
    const float v = p[a] < b.min[a] ? b.min[a] - p[a] : (p[a] > b.max[a] ? p[a] - b.max[a] : 0.0f);
    d2 += v * v;
  }
  return d2;
}

// A walk's stack: on the stack frame up to N entries (a ray query must not pay a heap
// allocation), in a vector beyond that, however deep the tree is.
template <class T, size_t N>
class WalkStack {
 public:
  bool empty() const { return size_ == 0; }
  [[gnu::always_inline]] void push_back(const T& v) {
    if (size_ < N) {
      local_[size_] = v;
    } else {
      spill_.push_back(v);
    }
    ++size_;
  }
  [[gnu::always_inline]] T pop() {
    --size_;
    if (size_ < N) return local_[size_];
    T v = spill_.back();
    spill_.pop_back();
    return v;
  }

 private:
  std::array<T, N> local_;
  std::vector<T> spill_;
  size_t size_ = 0;
};

struct Entry {
  int32_t node;
  float t0, t1;
  bool polygonsOnly;  // test this node's triangles, its children were pushed already
};

}  // namespace

// The walk shared by the closest-hit and any-hit queries. `visit(node)` tests the node's
// triangles and returns the current far bound (the best t so far), or -inf to stop.
template <class Visit>
void BspTree::Walk(const ray3& r, Visit&& visit) const {
  const std::span<const Node> nodes = nodes_;
  if (nodes.empty() || !FiniteDir(r.dir) || !(r.tMin <= r.tMax)) return;
  // Pieces lie within Epsilon() of their side of each ancestor's plane; the walk allows twice
  // that, so that a point at the edge of the band (a shared vertex) survives rounding.
  const float eps = 2.0f * epsilon_;
  const Slabs slabs(r);
  WalkStack<Entry, 128> stack;
  stack.push_back({0, r.tMin, r.tMax, false});
  float tBest = r.tMax;
  while (!stack.empty()) {
    const Entry e = stack.pop();
    if (e.t0 > tBest) continue;
    const BspTree::Node& n = nodes[size_t(e.node)];
    if (e.polygonsOnly) {
      // Only where the ray, near the plane, comes within the box of the node's own pieces: a
      // hit on one of their triangles elsewhere lies in a piece at another node, tested there.
      float t0 = e.t0, t1 = std::min(e.t1, tBest);
      if (!slabs.Clip(pieceBounds_[size_t(e.node)], t0, t1)) continue;
      tBest = visit(n);
      if (tBest == -kInf) return;
      continue;
    }
    float t0 = e.t0, t1 = std::min(e.t1, tBest);
    if (!slabs.Clip(n.bounds, t0, t1)) continue;
    const float ds = n.plane.Distance(r.origin), dd = n.plane.n * r.dir;
    // Most nodes see the whole interval on one side, beyond eps: go on to that child alone,
    // without a division or the stack.
    const float d0 = ds + t0 * dd, d1 = ds + t1 * dd;
    if (std::min(d0, d1) > eps || std::max(d0, d1) < -eps) {
      const int32_t child = d0 > 0.0f ? n.front : n.back;
      if (child >= 0) stack.push_back({child, t0, t1, false});
      continue;
    }
    // Where the ray is within eps of the plane: [tp - slack, tp + slack]. The side the ray
    // leaves gets [t0, tp + slack], the side it enters [tp - slack, t1], so that a piece within
    // eps of the plane on either side is in range.
    const float tp = -ds / dd, slack = eps / std::abs(dd);
    if (!std::isfinite(tp) || !std::isfinite(slack) || slack > t1 - t0) {
      // Along the plane, or within eps of it over the whole interval: decided by the middle.
      const float dm = ds + 0.5f * (t0 + t1) * dd;
      const float reach = std::abs(dd) * (t1 - t0) * 0.5f + eps;
      const bool toFront = dm > -reach, toBack = dm < reach;
      if (toFront && n.front >= 0) stack.push_back({n.front, t0, t1, false});
      if (toBack && n.back >= 0) stack.push_back({n.back, t0, t1, false});
      if (toFront && toBack && n.triangleRefCount > 0) stack.push_back({e.node, t0, t1, true});
      continue;
    }
    const int32_t leaving = dd > 0.0f ? n.back : n.front, entering = dd > 0.0f ? n.front : n.back;
    const float leaveT1 = std::min(t1, tp + slack), enterT0 = std::max(t0, tp - slack);
    // Popped in the order: the side left, the node's plane, the side entered.
    if (entering >= 0 && enterT0 <= t1) stack.push_back({entering, enterT0, t1, false});
    if (n.triangleRefCount > 0 && enterT0 <= t1 && leaveT1 >= t0)
      stack.push_back({e.node, enterT0, leaveT1, true});
    if (leaving >= 0 && t0 <= leaveT1) stack.push_back({leaving, t0, leaveT1, false});
  }
}

std::optional<hit3> BspTree::Intersect(const ray3& r) const {
  std::optional<hit3> best;
  const WatertightRay w(r);
  const auto refs = TriangleRefs();
  Walk(r, [&](const Node& n) {
    for (uint32_t i = n.firstTriangleRef; i < n.firstTriangleRef + n.triangleRefCount; ++i) {
      const uint32_t id = refs[i];
      // The full range for every triangle, as a loop over all of them would test it: the same
      // t to the bit, whatever the order the tree visits them in. Ties go to the lower id.
      std::optional<hit3> h = gimbal::Intersect(r, w, triangles_[id]);
      if (h && (!best || h->t < best->t || (h->t == best->t && id < best->primitive))) {
        h->primitive = id;
        best = h;
      }
    }
    return best ? best->t : r.tMax;
  });
  return best;
}

bool BspTree::IntersectP(const ray3& r) const {
  bool hit = false;
  const WatertightRay w(r);
  const auto refs = TriangleRefs();
  Walk(r, [&](const Node& n) {
    for (uint32_t i = n.firstTriangleRef; i < n.firstTriangleRef + n.triangleRefCount; ++i) {
      if (gimbal::IntersectP(r, w, triangles_[refs[i]])) {
        hit = true;
        return -kInf;
      }
    }
    return r.tMax;
  });
  return hit;
}

bool BspTree::IsSolid(const point3& p) const {
  if (nodes_.empty()) return false;
  int32_t i = 0;
  for (;;) {
    const Node& n = nodes_[size_t(i)];
    const int32_t next = n.plane.Distance(p) >= -epsilon_ ? n.front : n.back;
    if (next < 0) return next == kSolid;
    i = next;
  }
}

std::optional<SphereContact> BspTree::Nearest(const point3& p, float maxDistance) const {
  if (nodes_.empty() || !(maxDistance >= 0.0f)) return std::nullopt;
  float best2 = maxDistance == kInf ? kInf : maxDistance * maxDistance;
  std::optional<SphereContact> best;
  WalkStack<int32_t, 128> stack;
  stack.push_back(0);
  while (!stack.empty()) {
    const Node& n = nodes_[size_t(stack.pop())];
    if (BoxDistance2(n.bounds, p) > best2) continue;
    for (uint32_t i = n.firstTriangleRef; i < n.firstTriangleRef + n.triangleRefCount; ++i) {
      const uint32_t id = triangleRefs_[i];
      const point3 q = ClosestPoint(triangles_[id], p);
      const float d2 = (q - p).MagSquared();
      if (d2 < best2 || (d2 == best2 && (!best || id < best->triangle))) {
        best2 = d2;
        best = SphereContact{0.0f, {}, q, id, false};
      }
    }
    // The side holding p first (pushed last): its surface is likely nearer.
    const bool front = n.plane.Distance(p) >= 0.0f;
    const int32_t nearChild = front ? n.front : n.back, farChild = front ? n.back : n.front;
    if (farChild >= 0) stack.push_back(farChild);
    if (nearChild >= 0) stack.push_back(nearChild);
  }
  return best;
}

std::optional<SphereContact> BspTree::Contact(const bSphere3& s) const {
  const float radius = std::max(s.radius, 0.0f);
  const bool inside = stats_.closed && IsSolid(s.loc);
  std::optional<SphereContact> c = Nearest(s.loc, inside ? kInf : std::max(radius, epsilon_));
  if (!c) return std::nullopt;
  const point3 away = s.loc - c->point;
  const float dist = away.Mag();
  const point3 faceNormal = triangles_[c->triangle].Normal().Normalized();
  c->centreInside = inside;
  if (inside) {
    c->depth = radius + dist;
    c->normal = dist > 0.0f ? (c->point - s.loc) / dist : faceNormal;
  } else {
    c->depth = std::max(0.0f, radius - dist);
    c->normal = dist > 0.0f ? away / dist : faceNormal;
  }
  return c;
}

void BspTree::Order(const point3& eye, bool backToFront, std::vector<uint32_t>& out) const {
  out.clear();
  if (nodes_.empty()) return;
  out.reserve(polygons_.size());
  struct Item {
    int32_t node;
    bool polygonsOnly;
  };
  std::vector<Item> stack;
  stack.reserve(64);
  stack.push_back({0, false});
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    const Node& n = nodes_[size_t(it.node)];
    if (it.polygonsOnly) {
      for (uint32_t p = n.firstPolygon; p < n.firstPolygon + n.polygonCount; ++p) out.push_back(p);
      continue;
    }
    const bool eyeInFront = n.plane.Distance(eye) >= 0.0f;
    const int32_t nearChild = eyeInFront ? n.front : n.back,
                  farChild = eyeInFront ? n.back : n.front;
    const int32_t first = backToFront ? farChild : nearChild,
                  last = backToFront ? nearChild : farChild;
    if (last >= 0) stack.push_back({last, false});
    stack.push_back({it.node, true});
    if (first >= 0) stack.push_back({first, false});
  }
}

void BspTree::BackToFront(const point3& eye, std::vector<uint32_t>& out) const {
  Order(eye, true, out);
}
void BspTree::FrontToBack(const point3& eye, std::vector<uint32_t>& out) const {
  Order(eye, false, out);
}

}  // namespace gimbal
