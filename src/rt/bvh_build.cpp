// The BVH's build: a binary tree by the binned surface area heuristic, then collapsed to four
// children a node.
//
// Determinism: every split is a function of the triangles of its range alone, so the tree does
// not depend on the thread count. The top of the tree is split on the calling thread until the
// ranges are small; those subtrees are then built as tasks on the ThreadPool, each into its own
// node array, and joined in task order.
//
// No recursion: the builds and the collapse keep explicit stacks, and from binary depth
// kMaxSahDepth on a range is split at its median, so the depth stays below kMaxSahDepth +
// log2(triangles) + 1 and the traversal's fixed stack holds.
#include <emmintrin.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "bvh.hpp"
#include "gimbal/core/check.hpp"
#include "gimbal/core/thread_pool.hpp"

namespace gimbal::detail {
namespace {

constexpr int kBins = 32;
constexpr int kMaxSahDepth = 40;
// Cost units of the heuristic: a visit of a four-wide node, and a test of a block of four
// triangles. At 1.5 to 1 the bunny's leaves hold six triangles on average and trace as fast as
// at 1 to 1 (3.7), with 40% fewer nodes and a faster build.
constexpr double kTraversalCost = 1.5;
constexpr double kBlockCost = 1.0;

// Four floats a vector, the fourth 0, so that boxes grow by SSE2's minps and maxps.
struct alignas(16) Ref {
  float lo[4] = {0, 0, 0, 0};
  float hi[4] = {0, 0, 0, 0};
  float c[4] = {0, 0, 0, 0};  // the box's centre
  uint32_t id = 0;
};

constexpr float kInf = std::numeric_limits<float>::infinity();

struct alignas(16) Box {
  float lo[4] = {kInf, kInf, kInf, kInf};
  float hi[4] = {-kInf, -kInf, -kInf, -kInf};
  void Grow(const float* l, const float* h) {
    _mm_store_ps(lo, _mm_min_ps(_mm_load_ps(lo), _mm_load_ps(l)));
    _mm_store_ps(hi, _mm_max_ps(_mm_load_ps(hi), _mm_load_ps(h)));
  }
  void Grow(const Box& b) { Grow(b.lo, b.hi); }
  // Half the surface area, in double: boxes near float's range would overflow in float.
  double Area() const {
    if (lo[0] > hi[0]) return 0.0;
    const double dx = double(hi[0]) - lo[0], dy = double(hi[1]) - lo[1], dz = double(hi[2]) - lo[2];
    return dx * dy + dy * dz + dz * dx;
  }
};

// count == 0: an inner node with children left and right; else a leaf of refs [first, first +
// count).
struct BNode {
  Box box;
  uint32_t left = 0, right = 0;
  uint32_t first = 0, count = 0;
};

double Blocks(size_t n) { return double((n + 3) / 4); }

// The bin of a centre: (c - cmin) * scale clamped to the bins; c >= cmin, so the product is
// finite or +infinity (coordinates near float's range), never NaN.
int BinOf(float c, float cmin, float scale) {
  const float b = (c - cmin) * scale;
  return b < float(kBins - 1) ? (b > 0.0f ? int(b) : 0) : kBins - 1;
}

// kBins over the centres' extent along `axis`, or 0 when they do not spread enough to bin.
float BinScale(const Box& centres, int axis) {
  const double extent = double(centres.hi[axis]) - centres.lo[axis];
  if (!(extent > 1e-30)) return 0.0f;
  return float(kBins / extent * (1.0 - 1e-6));  // a hair less: the last centre in the last bin
}

struct Split {
  int axis = -1;
  int bin = 0;  // refs in bins below it go left
  double cost = std::numeric_limits<double>::infinity();
};

// The best binned split of refs[begin, end) with bounds `box`, or axis -1 when the centres do
// not spread along any axis.
Split FindSplit(const Ref* refs, size_t n, const Box& centres) {
  float scale[3], cmin[3];
  for (int a = 0; a < 3; ++a) {
    scale[a] = BinScale(centres, a);
    cmin[a] = centres.lo[a];
  }
  // One pass over the refs for the three axes.
  std::array<std::array<Box, kBins>, 3> boxes;
  std::array<std::array<size_t, kBins>, 3> counts{};
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      const int b = BinOf(refs[i].c[a], cmin[a], scale[a]);
      boxes[size_t(a)][size_t(b)].Grow(refs[i].lo, refs[i].hi);
      ++counts[size_t(a)][size_t(b)];
    }
  Split best;
  for (int axis = 0; axis < 3; ++axis) {
    if (scale[axis] == 0.0f) continue;
    const auto& bx = boxes[size_t(axis)];
    const auto& ct = counts[size_t(axis)];
    // Right-to-left sweep: the area and count of bins [b, kBins).
    std::array<double, kBins> rightArea{};
    std::array<size_t, kBins> rightCount{};
    Box acc;
    size_t cnt = 0;
    for (int b = kBins - 1; b > 0; --b) {
      acc.Grow(bx[size_t(b)]);
      cnt += ct[size_t(b)];
      rightArea[size_t(b)] = acc.Area();
      rightCount[size_t(b)] = cnt;
    }
    Box left;
    size_t leftCount = 0;
    for (int b = 1; b < kBins; ++b) {
      left.Grow(bx[size_t(b - 1)]);
      leftCount += ct[size_t(b - 1)];
      if (leftCount == 0 || rightCount[size_t(b)] == 0) continue;
      const double cost =
          left.Area() * double(leftCount) + rightArea[size_t(b)] * double(rightCount[size_t(b)]);
      if (cost < best.cost) best = {axis, b, cost};
    }
  }
  return best;
}

struct Builder {
  std::vector<Ref>& refs;
  size_t maxLeaf;  // kMaxLeafTriangles, or 1 for the instances' tree

  // Splits the root range into nodes; ranges of at most `stopAt` refs (when stopAt > 0) are left
  // as leaves marked in `pending` for a later build. Writes into `nodes` from index 0.
  void Build(uint32_t begin, uint32_t end, int depth0, size_t stopAt, std::vector<BNode>& nodes,
             std::vector<uint32_t>* pending) const {
    struct Item {
      uint32_t node, begin, end;
      int depth;
    };
    std::vector<Item> stack;
    nodes.push_back({});
    stack.push_back({0, begin, end, depth0});
    while (!stack.empty()) {
      const Item it = stack.back();
      stack.pop_back();
      Ref* r = refs.data() + it.begin;
      const size_t n = it.end - it.begin;
      Box box, centres;
      for (size_t i = 0; i < n; ++i) {
        box.Grow(r[i].lo, r[i].hi);
        centres.Grow(r[i].c, r[i].c);
      }
      nodes[it.node].box = box;
      nodes[it.node].first = it.begin;
      nodes[it.node].count = uint32_t(n);
      if (pending && n <= stopAt) {
        pending->push_back(it.node);
        continue;
      }
      size_t mid = 0;
      if (n <= std::min<size_t>(maxLeaf, 4)) continue;  // one block: never dearer than a split
      if (it.depth < kMaxSahDepth) {
        const Split s = FindSplit(r, n, centres);
        const double area = box.Area();
        const double leafCost = kBlockCost * Blocks(n);
        const double splitCost =
            kTraversalCost + (area > 0.0 ? kBlockCost / 4.0 * s.cost / area : 0.0);
        if (s.axis >= 0) {
          if (n <= maxLeaf && leafCost <= splitCost) continue;
          const float cmin = centres.lo[s.axis];
          const float scale = BinScale(centres, s.axis);
          Ref* m = std::partition(
              r, r + n, [&](const Ref& ref) { return BinOf(ref.c[s.axis], cmin, scale) < s.bin; });
          mid = size_t(m - r);
        }
      }
      if (mid == 0 || mid == n) {
        // No spread, or too deep: the median along the widest axis of the centres.
        int axis = 0;
        for (int a = 1; a < 3; ++a)
          if (double(centres.hi[a]) - centres.lo[a] > double(centres.hi[axis]) - centres.lo[axis])
            axis = a;
        mid = n / 2;
        std::nth_element(r, r + mid, r + n, [axis](const Ref& x, const Ref& y) {
          return x.c[axis] < y.c[axis] || (x.c[axis] == y.c[axis] && x.id < y.id);
        });
      }
      const uint32_t left = uint32_t(nodes.size());
      nodes.push_back({});
      nodes.push_back({});
      nodes[it.node].left = left;
      nodes[it.node].right = left + 1;
      nodes[it.node].count = 0;
      // The right one is pushed first so that the left is built (and laid out) first.
      stack.push_back({left + 1, it.begin + uint32_t(mid), it.end, it.depth + 1});
      stack.push_back({left, it.begin, it.begin + uint32_t(mid), it.depth + 1});
    }
  }
};

// Outward by a few float steps of the coordinate, and a little beyond for coordinates near 0:
// the slab test's products and the triangle test's shear round differently.
float PadDown(float x) { return x - (std::fabs(x) * 0x1p-20f + 1e-30f); }
float PadUp(float x) { return x + (std::fabs(x) * 0x1p-20f + 1e-30f); }

bool Usable(const triangle3& t) {
  for (const point3& p : {t.a, t.b, t.c})
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  // No area: the watertight test never hits it (the same double test).
  using D = double;
  const D ux = D(t.b.x) - D(t.a.x), uy = D(t.b.y) - D(t.a.y), uz = D(t.b.z) - D(t.a.z);
  const D vx = D(t.c.x) - D(t.a.x), vy = D(t.c.y) - D(t.a.y), vz = D(t.c.z) - D(t.a.z);
  return !(uy * vz - uz * vy == 0.0 && uz * vx - ux * vz == 0.0 && ux * vy - uy * vx == 0.0);
}

// The tree over `refs` (reordered): its four-wide nodes into `out`, each leaf made by
// makeLeaf(first ref, count).
template <class MakeLeaf>
void BuildTree(std::vector<Ref>& refs, size_t maxLeaf, ThreadPool& pool, Bvh4& out,
               MakeLeaf&& makeLeaf) {
  // The top on this thread, subtrees of at most `stopAt` refs as tasks.
  const Builder builder{refs, maxLeaf};
  std::vector<BNode> nodes;
  std::vector<uint32_t> pending;
  const size_t stopAt = std::max<size_t>(2048, refs.size() / 128);
  builder.Build(0, uint32_t(refs.size()), 0, stopAt, nodes, &pending);
  std::vector<std::vector<BNode>> sub(pending.size());
  // Depth of each pending node, for the median fallback: found by walking the top tree.
  std::vector<int> depth(nodes.size(), 0);
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].count == 0) depth[nodes[i].left] = depth[nodes[i].right] = depth[i] + 1;
  pool.Run(int(pending.size()), [&](int task, int) {
    const BNode& p = nodes[pending[size_t(task)]];
    builder.Build(p.first, p.first + p.count, depth[pending[size_t(task)]], 0, sub[size_t(task)],
                  nullptr);
  });
  for (size_t t = 0; t < pending.size(); ++t) {
    const uint32_t offset = uint32_t(nodes.size()) - 1;  // local index 0 takes the pending slot
    std::vector<BNode>& s = sub[t];
    auto fix = [&](uint32_t local) { return local == 0 ? pending[t] : local + offset; };
    for (size_t i = 0; i < s.size(); ++i) {
      BNode n = s[i];
      if (n.count == 0) {
        n.left = fix(n.left);
        n.right = fix(n.right);
      }
      if (i == 0)
        nodes[pending[t]] = n;
      else
        nodes.push_back(n);
    }
    s = {};
  }
  for (int a = 0; a < 3; ++a) {
    out.lo[a] = nodes[0].box.lo[a];
    out.hi[a] = nodes[0].box.hi[a];
  }

  // The collapse: each four-wide node takes the binary node's children and opens the largest
  // of them (by area) until it has four.
  out.nodes.reserve(nodes.size() / 2 + 1);
  auto leaf = [&](const BNode& b) {
    ++out.leaves;
    return makeLeaf(b.first, b.count);
  };
  if (nodes[0].count != 0) {
    out.root = leaf(nodes[0]);
    out.maxDepth = 1;
    return;
  }
  struct Item {
    uint32_t binary, wide;
    size_t depth;
  };
  std::vector<Item> stack;
  out.nodes.push_back({});
  out.root = 0;
  stack.push_back({0, 0, 1});
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    out.maxDepth = std::max(out.maxDepth, it.depth);
    std::array<uint32_t, 4> kids{nodes[it.binary].left, nodes[it.binary].right, 0, 0};
    int count = 2;
    while (count < 4) {
      int open = -1;
      double area = -1.0;
      for (int k = 0; k < count; ++k) {
        const BNode& b = nodes[kids[size_t(k)]];
        if (b.count == 0 && b.box.Area() > area) {
          area = b.box.Area();
          open = k;
        }
      }
      if (open < 0) break;
      const BNode& b = nodes[kids[size_t(open)]];
      kids[size_t(open)] = b.left;
      kids[size_t(count++)] = b.right;
    }
    BvhNode4 wide;
    for (int k = 0; k < 4; ++k) {
      for (int a = 0; a < 3; ++a) {
        wide.lo[a][k] = std::numeric_limits<float>::infinity();
        wide.hi[a][k] = -std::numeric_limits<float>::infinity();
      }
      wide.child[k] = kEmptyChild;
    }
    for (int k = 0; k < count; ++k) {
      const BNode& b = nodes[kids[size_t(k)]];
      for (int a = 0; a < 3; ++a) {
        wide.lo[a][k] = PadDown(b.box.lo[a]);
        wide.hi[a][k] = PadUp(b.box.hi[a]);
      }
      if (b.count != 0) {
        wide.child[k] = leaf(b);
        out.maxDepth = std::max(out.maxDepth, it.depth + 1);
      } else {
        wide.child[k] = uint32_t(out.nodes.size());
        out.nodes.push_back({});
        stack.push_back({kids[size_t(k)], wide.child[k], it.depth + 1});
      }
    }
    out.nodes[it.wide] = wide;
  }
  // At most kMaxSahDepth SAH levels, then medians: 40 + 32 binary levels for 2^32 refs.
  GIMBAL_CHECK(out.maxDepth <= kMaxWideDepth);
}

}  // namespace

Bvh4 BuildBvh4(std::span<const triangle3> tris, ThreadPool& pool) {
  Bvh4 out;
  std::vector<Ref> refs;
  refs.reserve(tris.size());
  for (size_t i = 0; i < tris.size(); ++i) {
    const triangle3& t = tris[i];
    if (!Usable(t)) continue;
    Ref r;
    const point3 lo = Min(Min(t.a, t.b), t.c), hi = Max(Max(t.a, t.b), t.c);
    for (int a = 0; a < 3; ++a) {
      r.lo[a] = lo[a];
      r.hi[a] = hi[a];
      r.c[a] = lo[a] * 0.5f + hi[a] * 0.5f;  // no overflow near float's range
    }
    r.id = uint32_t(i);
    refs.push_back(r);
  }
  if (refs.empty()) return out;
  GIMBAL_CHECK(refs.size() / 4 + 1 < kFirstMask);

  out.blocks.reserve(refs.size() / 3 + 1);
  auto makeLeaf = [&](uint32_t firstRef, uint32_t count) {
    std::array<uint32_t, kMaxLeafTriangles> ids{};
    GIMBAL_CHECK(count >= 1 && count <= ids.size());
    for (uint32_t i = 0; i < count; ++i) {
      // In id order, so that a leaf's lanes are taken as the brute-force loop takes them.
      uint32_t j = i;
      const uint32_t id = refs[firstRef + i].id;
      for (; j > 0 && ids[j - 1] > id; --j) ids[j] = ids[j - 1];
      ids[j] = id;
    }
    const uint32_t first = uint32_t(out.blocks.size());
    const uint32_t blocks = (count + 3) / 4;
    for (uint32_t k = 0; k < blocks; ++k) {
      TriBlock4 blk;
      for (int lane = 0; lane < 4; ++lane) {
        const uint32_t i = k * 4 + uint32_t(lane);
        if (i < count) {
          const triangle3& t = tris[ids[i]];
          const point3* v[3] = {&t.a, &t.b, &t.c};
          for (int vert = 0; vert < 3; ++vert)
            for (int a = 0; a < 3; ++a) blk.p[vert][a][lane] = (*v[vert])[a];
          blk.id[lane] = ids[i];
        } else {
          for (auto& vert : blk.p)
            for (auto& axis : vert) axis[lane] = std::numeric_limits<float>::quiet_NaN();
          blk.id[lane] = hit3::kNoId;
        }
      }
      out.blocks.push_back(blk);
    }
    return kLeafBit | (blocks - 1) << kBlockShift | first;
  };
  BuildTree(refs, size_t(kMaxLeafTriangles), pool, out, makeLeaf);
  return out;
}

Bvh4 BuildInstanceBvh4(std::span<const InstanceBox> boxes, ThreadPool& pool) {
  Bvh4 out;
  std::vector<Ref> refs;
  refs.reserve(boxes.size());
  for (const InstanceBox& b : boxes) {
    Ref r;
    bool finite = true;
    for (int a = 0; a < 3; ++a) {
      r.lo[a] = b.lo[a];
      r.hi[a] = b.hi[a];
      r.c[a] = b.lo[a] * 0.5f + b.hi[a] * 0.5f;
      finite = finite && std::isfinite(b.lo[a]) && std::isfinite(b.hi[a]) && b.lo[a] <= b.hi[a];
    }
    r.id = b.instance;
    if (finite) refs.push_back(r);
  }
  if (refs.empty()) return out;
  GIMBAL_CHECK(refs.size() < kFirstMask);
  BuildTree(refs, 1, pool, out,
            [&](uint32_t firstRef, uint32_t) { return kLeafBit | refs[firstRef].id; });
  return out;
}

}  // namespace gimbal::detail
