// The SAH kd-tree: the event-sorting build, the flattening into 8-byte nodes, the walk, and the
// Accel back end over it.
#include "kdtree.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "gimbal/core/check.hpp"
#include "gimbal/core/thread_pool.hpp"

namespace gimbal::detail {
namespace {

constexpr float kMaxT = std::numeric_limits<float>::max();
constexpr double kInfD = std::numeric_limits<double>::infinity();
// The walk's stack holds one entry per level at most.
constexpr size_t kMaxDepth = 60;
constexpr size_t kStackSize = 64;
static_assert(kMaxDepth < kStackSize);
// The top levels build on one thread; the subtrees from this depth are tasks.
constexpr int kTaskDepth = 5;
// Above it, nodes of this many triangles sweep and split their three axes as three tasks.
constexpr uint32_t kParallelCount = 4096;
// The position tolerance of the walk, relative to the largest coordinate of the scene and the
// ray's origin: 64 float ulps. The watertight test's sheared coordinates and its t carry a few
// ulps of that magnitude; the clipped boxes of the build are rounded outwards.
constexpr double kTolerance = 0x1p-17;

bool Finite(const point3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// Never hit by the watertight test: a vertex not finite, or (b - a) ^ (c - a) = 0 in double.
bool Hittable(const triangle3& t) {
  if (!Finite(t.a) || !Finite(t.b) || !Finite(t.c)) return false;
  using D = double;
  const D ux = D(t.b.x) - D(t.a.x), uy = D(t.b.y) - D(t.a.y), uz = D(t.b.z) - D(t.a.z);
  const D vx = D(t.c.x) - D(t.a.x), vy = D(t.c.y) - D(t.a.y), vz = D(t.c.z) - D(t.a.z);
  return !(uy * vz - uz * vy == 0.0 && uz * vx - ux * vz == 0.0 && ux * vy - uy * vx == 0.0);
}

aabb3 BoxOf(const triangle3& t) { return aabb3().Expand(t.a).Expand(t.b).Expand(t.c); }

// ---------------------------------------------------------------------------------------------
// The build.

// A triangle's box on one axis: where it ends, lies flat, or starts. At one position the ends
// come first, so that a plane there has the ending triangles below it and the starting ones
// above.
enum EventType : uint8_t { kEnd = 0, kPlanar = 1, kStart = 2 };

struct Event {
  float pos;
  uint32_t tri;
  uint8_t type;
};

bool operator<(const Event& a, const Event& b) {
  if (a.pos != b.pos) return a.pos < b.pos;
  if (a.type != b.type) return a.type < b.type;
  return a.tri < b.tri;
}

using Events = std::vector<Event>;

void AddEvents(const aabb3& box, uint32_t tri, std::array<Events, 3>& ev) {
  for (int k = 0; k < 3; ++k) {
    if (box.min[k] == box.max[k]) {
      ev[size_t(k)].push_back({box.min[k], tri, kPlanar});
    } else {
      ev[size_t(k)].push_back({box.min[k], tri, kStart});
      ev[size_t(k)].push_back({box.max[k], tri, kEnd});
    }
  }
}

// A node to build: its voxel, its triangles' events on each axis (sorted), their count.
struct Work {
  aabb3 voxel;
  std::array<Events, 3> ev;
  uint32_t count = 0;
  size_t depth = 0;
  uint32_t parent = 0;  // the node whose `above` this is, in the same builder
  bool isAbove = false;
};

// Nodes as the builders make them: children by index within the builder, leaves' triangles in
// its index list, or a subtree left to task `first`.
struct BuildNode {
  enum Kind : uint8_t { kInner, kLeaf, kTask } kind = kLeaf;
  uint8_t axis = 0;
  float split = 0.0f;
  uint32_t below = 0, above = 0;  // inner
  uint32_t first = 0, count = 0;  // leaf: the index list's range; task: the task
};

double Area(double dx, double dy, double dz) { return 2.0 * (dx * dy + dy * dz + dz * dx); }

// Rounded outwards: the float at or below (`down`) or at or above x.
float RoundOut(double x, bool down) {
  float f = float(x);
  if (down && double(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  if (!down && double(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

// The box of the part of `t` inside `voxel` (clipped in double, rounded outwards, within
// `fallback`, the triangle's own box within the voxel): the perfect split's bounds. `fallback`
// when rounding clips it all away.
aabb3 ClippedBox(const triangle3& t, const aabb3& voxel, const aabb3& fallback) {
  struct P {
    double v[3];
  };
  P a[16], b[16];
  int n = 3;
  for (int i = 0; i < 3; ++i) {
    const point3& p = i == 0 ? t.a : (i == 1 ? t.b : t.c);
    a[i] = {{p.x, p.y, p.z}};
  }
  P* in = a;
  P* out = b;
  for (int k = 0; k < 3 && n > 0; ++k) {
    for (int side = 0; side < 2 && n > 0; ++side) {
      const double plane = side == 0 ? double(voxel.min[k]) : double(voxel.max[k]);
      const double sign = side == 0 ? 1.0 : -1.0;  // inside: sign * (x - plane) >= 0
      bool allInside = true;
      for (int i = 0; i < n && allInside; ++i) allInside = sign * (in[i].v[k] - plane) >= 0.0;
      if (allInside) continue;  // most planes of a cell cut nothing
      int m = 0;
      for (int i = 0; i < n; ++i) {
        const P& p = in[i];
        const P& q = in[(i + 1) % n];
        const double dp = sign * (p.v[k] - plane), dq = sign * (q.v[k] - plane);
        if (dp >= 0.0) out[m++] = p;
        if ((dp >= 0.0) != (dq >= 0.0)) {
          const double s = dp / (dp - dq);
          P x;
          for (int j = 0; j < 3; ++j) x.v[j] = p.v[j] + (q.v[j] - p.v[j]) * s;
          x.v[k] = plane;
          out[m++] = x;
        }
      }
      n = m;
      std::swap(in, out);
    }
  }
  if (n == 0) return fallback;
  double lo[3] = {kInfD, kInfD, kInfD}, hi[3] = {-kInfD, -kInfD, -kInfD};
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < 3; ++j) {
      lo[j] = std::min(lo[j], in[i].v[j]);
      hi[j] = std::max(hi[j], in[i].v[j]);
    }
  }
  // The interpolated points carry a few double ulps of the largest coordinate involved, which
  // for huge triangles are far more than a float ulp of the result.
  double big = 0.0;
  for (int j = 0; j < 3; ++j)
    big = std::max({big, std::fabs(double(t.a[j])), std::fabs(double(t.b[j])),
                    std::fabs(double(t.c[j])), std::fabs(double(voxel.min[j])),
                    std::fabs(double(voxel.max[j]))});
  const double err = 0x1p-49 * big;
  for (int j = 0; j < 3; ++j) {
    lo[j] -= err;
    hi[j] += err;
  }
  aabb3 box;
  for (int j = 0; j < 3; ++j) {
    box.min[j] = std::max(RoundOut(lo[j], true), fallback.min[j]);
    box.max[j] = std::min(RoundOut(hi[j], false), fallback.max[j]);
    if (box.min[j] > box.max[j]) return fallback;
  }
  return box;
}

struct Plane {
  double cost = kInfD;
  int axis = -1;
  float pos = 0.0f;
  bool planarLeft = false;
};

class Builder {
 public:
  // `pool`: where the top levels run their axes (null: on the calling thread).
  Builder(std::span<const triangle3> tris, const KdBuildOptions& o, size_t depthBound,
          double minCell, ThreadPool* pool)
      : tris_(tris), options_(o), depthBound_(depthBound), minCell_(minCell), pool_(pool) {}

  std::vector<BuildNode> nodes;
  std::vector<uint32_t> indices;
  size_t maxDepth = 0;

  // Builds the subtree of `root` depth first; nodes at `taskDepth` (if set) go to `tasks` as
  // the roots of subtrees built apart. `side` is scratch, one byte per triangle.
  void Run(Work root, std::vector<uint8_t>& side, size_t taskDepth, std::vector<Work>* tasks) {
    std::vector<Work> stack;
    stack.push_back(std::move(root));
    while (!stack.empty()) {
      Work w = std::move(stack.back());
      stack.pop_back();
      const uint32_t self = uint32_t(nodes.size());
      nodes.emplace_back();
      if (w.isAbove) nodes[w.parent].above = self;
      maxDepth = std::max(maxDepth, w.depth);
      if (tasks && w.depth == taskDepth && w.count > 0) {
        nodes[self].kind = BuildNode::kTask;
        nodes[self].first = uint32_t(tasks->size());
        w.isAbove = false;
        tasks->push_back(std::move(w));
        continue;
      }
      const Plane p = w.count > 0 && w.depth < depthBound_ ? FindPlane(w) : Plane{};
      if (p.axis < 0 || p.cost >= double(options_.intersectCost) * w.count) {
        MakeLeaf(w, self);
        continue;
      }
      auto [below, above] = Split(w, p, side);
      nodes[self].kind = BuildNode::kInner;
      nodes[self].axis = uint8_t(p.axis);
      nodes[self].split = p.pos;
      nodes[self].below = self + 1;
      above.parent = self;
      above.isAbove = true;
      stack.push_back(std::move(above));
      stack.push_back(std::move(below));  // next, so at self + 1
    }
  }

 private:
  void MakeLeaf(const Work& w, uint32_t self) {
    BuildNode& n = nodes[self];
    n.kind = BuildNode::kLeaf;
    n.first = uint32_t(indices.size());
    // Every triangle has one start or planar event on an axis.
    for (const Event& e : w.ev[0])
      if (e.type != kEnd) indices.push_back(e.tri);
    std::sort(indices.begin() + n.first, indices.end());
    n.count = uint32_t(indices.size() - n.first);
  }

  // The sweep of Wald and Havran: at each position, the triangles ending there leave the count
  // above, the planar ones are tried on either side, and the starting ones join the count below.
  // The three axes run as tasks at the top levels; the first least cost in axis order wins, as
  // on one thread.
  Plane FindPlane(const Work& w) const {
    std::array<Plane, 3> best;
    if (pool_ && w.count >= kParallelCount) {
      pool_->Run(3, [&](int k, int) { best[size_t(k)] = Sweep(w, k); });
    } else {
      for (int k = 0; k < 3; ++k) best[size_t(k)] = Sweep(w, k);
    }
    Plane p;
    for (const Plane& b : best)
      if (b.cost < p.cost) p = b;
    return p;
  }

  Plane Sweep(const Work& w, int k) const {
    Plane best;
    const aabb3& v = w.voxel;
    const double ext[3] = {double(v.max.x) - v.min.x, double(v.max.y) - v.min.y,
                           double(v.max.z) - v.min.z};
    const double area = Area(ext[0], ext[1], ext[2]);
    if (!(area > 0.0) || !std::isfinite(area) || !(ext[k] > minCell_)) return best;
    const double kt = options_.traversalCost, ki = options_.intersectCost;
    const double invArea = 1.0 / area;
    const double e1 = ext[(k + 1) % 3], e2 = ext[(k + 2) % 3];
    const double cap = 2.0 * e1 * e2, ring = 2.0 * (e1 + e2);
    const Events& ev = w.ev[size_t(k)];
    size_t nl = 0, nr = w.count;
    for (size_t i = 0; i < ev.size();) {
      const float pos = ev[i].pos;
      size_t ends = 0, planar = 0, starts = 0;
      for (; i < ev.size() && ev[i].pos == pos && ev[i].type == kEnd; ++i) ++ends;
      for (; i < ev.size() && ev[i].pos == pos && ev[i].type == kPlanar; ++i) ++planar;
      for (; i < ev.size() && ev[i].pos == pos && ev[i].type == kStart; ++i) ++starts;
      nr -= planar + ends;
      if (pos > v.min[k] && pos < v.max[k]) {
        const double dl = double(pos) - v.min[k], dr = double(v.max[k]) - pos;
        const double pl = (cap + ring * dl) * invArea, pr = (cap + ring * dr) * invArea;
        auto cost = [&](size_t l, size_t r) {
          const double c = kt + ki * (pl * double(l) + pr * double(r));
          return l == 0 || r == 0 ? c * options_.emptyBonus : c;
        };
        const double left = cost(nl + planar, nr), right = cost(nl, nr + planar);
        const double c = std::min(left, right);
        if (c < best.cost) best = {c, k, pos, left <= right};
      }
      nl += starts + planar;
    }
    return best;
  }

  enum Side : uint8_t { kBoth = 0, kLeftOnly = 1, kRightOnly = 2 };

  std::pair<Work, Work> Split(Work& w, const Plane& p, std::vector<uint8_t>& side) const {
    const size_t k = size_t(p.axis);
    for (const Event& e : w.ev[k]) side[e.tri] = kBoth;
    for (const Event& e : w.ev[k]) {
      if (e.type == kEnd && e.pos <= p.pos) {
        side[e.tri] = kLeftOnly;
      } else if (e.type == kStart && e.pos >= p.pos) {
        side[e.tri] = kRightOnly;
      } else if (e.type == kPlanar) {
        const bool left = e.pos < p.pos || (e.pos == p.pos && p.planarLeft);
        side[e.tri] = left ? kLeftOnly : kRightOnly;
      }
    }
    Work l, r;
    l.voxel = r.voxel = w.voxel;
    l.voxel.max[int(k)] = p.pos;
    r.voxel.min[int(k)] = p.pos;
    l.depth = r.depth = w.depth + 1;
    uint32_t onlyLeft = 0, onlyRight = 0;
    std::array<Events, 3> newL, newR;
    for (const Event& e : w.ev[k]) {
      if (e.type == kEnd) continue;  // one event a triangle
      if (side[e.tri] == kLeftOnly) ++onlyLeft;
      if (side[e.tri] == kRightOnly) ++onlyRight;
      if (side[e.tri] != kBoth) continue;
      const triangle3& t = tris_[e.tri];
      const aabb3 raw = BoxOf(t);
      aabb3 fl = raw, fr = raw;  // the fallbacks: the raw box within each child
      for (int j = 0; j < 3; ++j) {
        fl.min[j] = std::max(fl.min[j], l.voxel.min[j]);
        fl.max[j] = std::min(fl.max[j], l.voxel.max[j]);
        fr.min[j] = std::max(fr.min[j], r.voxel.min[j]);
        fr.max[j] = std::min(fr.max[j], r.voxel.max[j]);
      }
      AddEvents(ClippedBox(t, l.voxel, fl), e.tri, newL);
      AddEvents(ClippedBox(t, r.voxel, fr), e.tri, newR);
    }
    uint32_t straddling = 0;
    for (const Event& e : newL[k])
      if (e.type != kEnd) ++straddling;
    // Each child's list: the parent's events of the triangles on its side alone, in order,
    // merged with the cut triangles' new ones, sorted; sized exactly, in one allocation.
    auto fill = [&](size_t j) {
      std::sort(newL[j].begin(), newL[j].end());
      std::sort(newR[j].begin(), newR[j].end());
      size_t nl = newL[j].size(), nr = newR[j].size();
      for (const Event& e : w.ev[j]) {
        nl += side[e.tri] == kLeftOnly;
        nr += side[e.tri] == kRightOnly;
      }
      l.ev[j].resize(nl);
      r.ev[j].resize(nr);
      size_t ol = 0, orr = 0, xl = 0, xr = 0;
      const Events &al = newL[j], &ar = newR[j];
      for (const Event& e : w.ev[j]) {
        if (side[e.tri] == kLeftOnly) {
          while (xl < al.size() && al[xl] < e) l.ev[j][ol++] = al[xl++];
          l.ev[j][ol++] = e;
        } else if (side[e.tri] == kRightOnly) {
          while (xr < ar.size() && ar[xr] < e) r.ev[j][orr++] = ar[xr++];
          r.ev[j][orr++] = e;
        }
      }
      while (xl < al.size()) l.ev[j][ol++] = al[xl++];
      while (xr < ar.size()) r.ev[j][orr++] = ar[xr++];
      w.ev[j] = Events();  // the parent's are done with
    };
    if (pool_ && w.count >= kParallelCount) {
      pool_->Run(3, [&](int j, int) { fill(size_t(j)); });
    } else {
      for (size_t j = 0; j < 3; ++j) fill(j);
    }
    l.count = onlyLeft + straddling;
    r.count = onlyRight + straddling;
    return {std::move(l), std::move(r)};
  }

  std::span<const triangle3> tris_;
  KdBuildOptions options_;
  size_t depthBound_;
  double minCell_;  // no voxel thinner than this is split across
  ThreadPool* pool_;
};

}  // namespace

KdTree KdTree::Build(std::vector<triangle3> triangles, const KdBuildOptions& options) {
  KdTree tree;
  tree.triangles_ = std::move(triangles);
  const std::vector<triangle3>& tris = tree.triangles_;
  GIMBAL_CHECK(tris.size() < (size_t(1) << 30));
  ThreadPool pool(options.threads);

  // The root: every triangle that can be hit, its box its events.
  Work root;
  std::vector<aabb3> boxes(tris.size());
  std::vector<uint8_t> hittable(tris.size());
  pool.Run(int(std::min<size_t>(64, tris.size() / 4096 + 1)), [&](int task, int) {
    const size_t tasks = std::min<size_t>(64, tris.size() / 4096 + 1);
    const size_t lo = tris.size() * size_t(task) / tasks,
                 hi = tris.size() * size_t(task + 1) / tasks;
    for (size_t i = lo; i < hi; ++i) {
      hittable[i] = Hittable(tris[i]) ? 1 : 0;
      if (hittable[i]) boxes[i] = BoxOf(tris[i]);
    }
  });
  for (size_t i = 0; i < tris.size(); ++i) {
    if (!hittable[i]) continue;
    root.voxel.Expand(boxes[i]);
    ++root.count;
  }
  for (Events& e : root.ev) e.reserve(2 * root.count);
  for (size_t i = 0; i < tris.size(); ++i)
    if (hittable[i]) AddEvents(boxes[i], uint32_t(i), root.ev);
  boxes = {};
  pool.Run(3, [&](int k, int) { std::sort(root.ev[size_t(k)].begin(), root.ev[size_t(k)].end()); });

  tree.bounds_ = root.voxel;
  if (!root.voxel.IsEmpty()) {
    for (int k = 0; k < 3; ++k)
      tree.scale_ = std::max({tree.scale_, std::fabs(double(root.voxel.min[k])),
                              std::fabs(double(root.voxel.max[k]))});
  }
  const double n = double(std::max<size_t>(1, root.count));
  tree.depthBound_ = std::min(kMaxDepth, size_t(8.0 + 1.3 * std::log2(n)));

  // Cells a millionth of the scene across save nothing: where many triangles meet at a vertex,
  // the cost would have the build split around it down to the depth bound.
  const point3 ext = root.voxel.IsEmpty() ? point3() : root.voxel.Extent();
  const double minCell = 1e-6 * std::max({double(ext.x), double(ext.y), double(ext.z)});

  // The top levels, then their subtrees as tasks.
  std::vector<Builder> builders;
  builders.emplace_back(tris, options, tree.depthBound_, minCell, &pool);
  std::vector<Work> tasks;
  std::vector<std::vector<uint8_t>> side(size_t(pool.Size()), std::vector<uint8_t>());
  side[0].resize(tris.size());
  builders[0].Run(std::move(root), side[0], size_t(kTaskDepth), &tasks);
  for (size_t i = 0; i < tasks.size(); ++i)
    builders.emplace_back(tris, options, tree.depthBound_, minCell, nullptr);
  pool.Run(int(tasks.size()), [&](int task, int worker) {
    std::vector<uint8_t>& s = side[size_t(worker)];
    if (s.size() != tris.size()) s.resize(tris.size());
    builders[size_t(task) + 1].Run(std::move(tasks[size_t(task)]), s, 0, nullptr);
  });

  // Flattened depth first, so that each inner node's child below is the next node.
  struct Pending {
    uint32_t builder, node;
    uint32_t parent;
    bool isAbove;
    size_t depth;
  };
  std::vector<Pending> stack = {{0, 0, 0, false, 0}};
  while (!stack.empty()) {
    Pending p = stack.back();
    stack.pop_back();
    const BuildNode* b = &builders[p.builder].nodes[p.node];
    if (b->kind == BuildNode::kTask) {
      p.builder = b->first + 1;
      p.node = 0;
      b = &builders[p.builder].nodes[0];
    }
    const uint32_t self = uint32_t(tree.nodes_.size());
    GIMBAL_CHECK(self < (uint32_t(1) << 30));
    if (p.isAbove) tree.nodes_[p.parent].bits |= self << 2;
    tree.maxDepth_ = std::max(tree.maxDepth_, p.depth);
    KdNode node;
    if (b->kind == BuildNode::kLeaf) {
      node.first = uint32_t(tree.indices_.size());
      node.bits = 3u | (b->count << 2);
      const std::vector<uint32_t>& from = builders[p.builder].indices;
      tree.indices_.insert(tree.indices_.end(), from.begin() + b->first,
                           from.begin() + b->first + b->count);
      ++tree.leaves_;
      tree.nodes_.push_back(node);
      continue;
    }
    node.split = b->split;
    node.bits = b->axis;
    tree.nodes_.push_back(node);
    stack.push_back({p.builder, b->above, self, true, p.depth + 1});
    stack.push_back({p.builder, b->below, self, false, p.depth + 1});
  }
  return tree;
}

size_t KdTree::Bytes() const {
  return nodes_.size() * sizeof(KdNode) + indices_.size() * sizeof(uint32_t) +
         triangles_.size() * sizeof(triangle3);
}

// ---------------------------------------------------------------------------------------------
// The walk.

namespace {

bool Better(const hit3& h, uint32_t id, const std::optional<hit3>& best) {
  return !best || h.t < best->t || (h.t == best->t && id < best->primitive);
}

}  // namespace

template <bool kAny>
bool KdTree::TestAll(const ray3& r, std::optional<hit3>* best) const {
  const WatertightRay w(r);
  for (size_t i = 0; i < triangles_.size(); ++i) {
    if constexpr (kAny) {
      if (gimbal::IntersectP(r, w, triangles_[i])) return true;
    } else if (std::optional<hit3> h = gimbal::Intersect(r, w, triangles_[i])) {
      if (Better(*h, uint32_t(i), *best)) {
        *best = h;
        (*best)->primitive = uint32_t(i);
      }
    }
  }
  return best && best->has_value();
}

template <bool kAny>
bool KdTree::Walk(const ray3& r, std::optional<hit3>* best) const {
  if (!Finite(r.dir) || (r.dir.x == 0.0f && r.dir.y == 0.0f && r.dir.z == 0.0f)) return false;
  // The watertight test clamps the range so; what it does with a range that is not one (NaN,
  // reversed) or an origin that is not finite is left to it, triangle by triangle.
  const float lo = r.tMin < -kMaxT ? -kMaxT : r.tMin;
  const float hi = r.tMax > kMaxT ? kMaxT : r.tMax;
  if (!Finite(r.origin) || !(lo <= hi)) return TestAll<kAny>(r, best);
  if (nodes_.empty() || bounds_.IsEmpty()) return false;

  const double o[3] = {r.origin.x, r.origin.y, r.origin.z};
  const double d[3] = {r.dir.x, r.dir.y, r.dir.z};
  const double tol =
      kTolerance * (scale_ + std::max({std::fabs(o[0]), std::fabs(o[1]), std::fabs(o[2])}));
  double inv[3], slack[3];
  double t0 = lo, t1 = hi;
  for (int a = 0; a < 3; ++a) {
    inv[a] = d[a] != 0.0 ? 1.0 / d[a] : 0.0;
    slack[a] = tol * std::fabs(inv[a]);
    const double bmin = bounds_.min[a], bmax = bounds_.max[a];
    if (d[a] == 0.0) {
      if (o[a] < bmin - tol || o[a] > bmax + tol) return false;
      continue;
    }
    double ta = (bmin - o[a]) * inv[a], tb = (bmax - o[a]) * inv[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta - slack[a]);
    t1 = std::min(t1, tb + slack[a]);
  }
  if (!(t0 <= t1)) return false;

  const WatertightRay w(r);
  struct Entry {
    uint32_t node;
    double t0, t1;
  };
  Entry stack[kStackSize];
  size_t sp = 0;
  uint32_t node = 0;
  double bestT = kInfD;
  for (;;) {
    const KdNode* n = &nodes_[node];
    while (!n->IsLeaf()) {
      const int a = n->Axis();
      const double s = n->split;
      const uint32_t below = node + 1, above = n->Above();
      if (d[a] == 0.0) {
        // Parallel to the plane: the side of the origin, both when it is on the plane.
        const bool b = o[a] <= s + tol, ab = o[a] >= s - tol;
        if (b && ab) stack[sp++] = {above, t0, t1};
        node = b ? below : above;
      } else {
        const double ts = (s - o[a]) * inv[a];
        const double tsLo = ts - slack[a], tsHi = ts + slack[a];
        const uint32_t nearN = d[a] > 0.0 ? below : above, farN = d[a] > 0.0 ? above : below;
        const bool visitNear = tsHi >= t0, visitFar = tsLo <= t1;
        if (visitNear && visitFar) {
          stack[sp++] = {farN, std::max(t0, tsLo), t1};
          node = nearN;
          t1 = std::min(t1, tsHi);
        } else if (visitNear) {
          node = nearN;
          t1 = std::min(t1, tsHi);
        } else {
          node = farN;
          t0 = std::max(t0, tsLo);
        }
      }
      n = &nodes_[node];
    }
    const uint32_t* ids = indices_.data() + n->first;
    for (uint32_t i = 0, count = n->Count(); i < count; ++i) {
      const uint32_t id = ids[i];
      if constexpr (kAny) {
        if (gimbal::IntersectP(r, w, triangles_[id])) return true;
      } else if (std::optional<hit3> h = gimbal::Intersect(r, w, triangles_[id])) {
        if (Better(*h, id, *best)) {
          *best = h;
          (*best)->primitive = id;
          bestT = h->t;
        }
      }
    }
    // The next node that may hold a hit at or before the best: a hit there lies within the
    // widened interval of a leaf that holds its triangle.
    for (;;) {
      if (sp == 0) return !kAny && best->has_value();
      const Entry& e = stack[--sp];
      if (!kAny && e.t0 > bestT) continue;
      node = e.node;
      t0 = e.t0;
      t1 = e.t1;
      break;
    }
  }
}

std::optional<hit3> KdTree::Intersect(const ray3& r) const {
  std::optional<hit3> best;
  Walk<false>(r, &best);
  return best;
}

bool KdTree::IntersectP(const ray3& r) const { return Walk<true>(r, nullptr); }

// ---------------------------------------------------------------------------------------------
// The back end.

namespace {

class KdTreeAccel final : public Accel {
 public:
  KdTreeAccel(WorldSoup soup, const AccelOptions& options) : soup_(std::move(soup)) {
    KdBuildOptions o;
    o.threads = options.threads;
    const size_t n = soup_.triangles.size();
    tree_ = KdTree::Build(std::move(soup_.triangles), o);
    soup_.triangles = {};
    stats_.kind = AccelKind::KdTree;
    stats_.triangles = n;
    stats_.nodes = tree_.Nodes().size();
    stats_.leaves = tree_.Leaves();
    stats_.maxDepth = tree_.MaxDepth();
    stats_.bytes = tree_.Bytes();
  }

  std::optional<hit3> Intersect(const ray3& r) const override {
    std::optional<hit3> h = tree_.Intersect(r);
    if (h) soup_.Identify(h->primitive, *h);
    return h;
  }
  bool IntersectP(const ray3& r) const override { return tree_.IntersectP(r); }

 private:
  WorldSoup soup_;
  KdTree tree_;
};

}  // namespace

std::unique_ptr<Accel> MakeKdTreeAccel(WorldSoup soup, const AccelOptions& options) {
  return std::make_unique<KdTreeAccel>(std::move(soup), options);
}

}  // namespace gimbal::detail
