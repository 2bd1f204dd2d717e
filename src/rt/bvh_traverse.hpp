// Private to rt: the BVH's traversal, one template over the node and leaf kernels, so that the
// scalar reference, the SSE2 path and the AVX2 path walk the tree by the same steps.
//
// The node test is the slab test against four boxes. A direction component of 0 gives infinite
// reciprocals and, for an origin on a slab's plane, 0 * infinity = NaN; the running maximum and
// minimum keep their previous value for a NaN (as SSE's maxps and minps with the running value
// second do), so such a slab bounds nothing, which never loses a hit. The far distance, the
// ray's end included, is widened by 2^-20 of itself and the boxes were widened at the build:
// the slab products round, and the triangle test's t rounds too (a ray aimed at a vertex on a
// box's face can hit at a t an ulp before the box's entry), and a box holding a triangle that
// ties with the closest hit so far must still be opened, for its lower id.
//
// The triangle kernels repeat the float steps of the math core's watertight test (triangle3.cpp)
// lane by lane, in the same order and without fused multiply-adds, so that a lane's verdict, t
// and weights are the scalar test's bits. Lanes on which the scalar test would go on in double
// (an edge function of exactly 0, or an overflow) are handed to the scalar test itself.
#pragma once

#include <emmintrin.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "bvh.hpp"
#include "gimbal/core/check.hpp"

#if defined(__clang__)
#pragma clang fp contract(off)
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

namespace gimbal::detail {

constexpr float kMaxT = std::numeric_limits<float>::max();
constexpr float kFarWiden = 0x1p-20f;
// The deepest four-wide tree pushes at most three children a level.
constexpr int kStackSize = 3 * int(kMaxWideDepth) + 4;

// The next float above a finite t (std::nextafter is a library call).
inline float NextUp(float t) {
  if (t == 0.0f) return std::numeric_limits<float>::denorm_min();
  uint32_t bits;
  std::memcpy(&bits, &t, 4);
  bits = t > 0.0f ? bits + 1 : bits - 1;
  std::memcpy(&t, &bits, 4);
  return t;
}

// A ray as the kernels want it: the original and its watertight constants, the reciprocal
// direction, the permuted origin and shears, and the range the triangle test clamps to.
struct TraceRay {
  ray3 r;  // r.tMax narrows to just past the closest hit so far (see Narrow)
  float org[3], inv[3];
  int neg[3];    // 1 where the direction's sign bit is set: the near side of a slab is hi
  float lo, hi;  // [tMin, tMax] within float's range
  // False: nothing can be hit (an origin or direction that is not finite, or a direction of 0).
  // A direction so short that the watertight shears overflow stays valid and gets NaN shears,
  // which no triangle passes, in every kernel.
  bool valid;
  float tMax0;  // the ray's own tMax
  // For the SSE2 node test: the origin and reciprocal broadcast, and for each axis the offsets
  // (in floats from BvhNode4::lo) of the near and the far bounds.
  __m128 o4[3], inv4[3];
  int nearOff[3], farOff[3];
  // The watertight test's constants, made by Shear at the first leaf: most rays of a frame
  // miss at the nodes and never need them.
  mutable bool sheared = false;
  mutable WatertightRay w;
  mutable float ok[3];  // org[kx], org[ky], org[kz]

  // `ownTMax`: the tMax of the ray this one stands for (an instance's object-space ray starts
  // with the world ray's narrowed range).
  explicit TraceRay(const ray3& ray) : TraceRay(ray, ray.tMax) {}
  TraceRay(const ray3& ray, float ownTMax) : r(ray) {
    bool finite = true, zero = true;
    for (int a = 0; a < 3; ++a) {
      org[a] = ray.origin[a];
      inv[a] = 1.0f / ray.dir[a];
      neg[a] = std::signbit(ray.dir[a]) ? 1 : 0;
      finite = finite && std::isfinite(org[a]) && std::isfinite(ray.dir[a]);
      zero = zero && ray.dir[a] == 0.0f;
    }
    lo = ray.tMin < -kMaxT ? -kMaxT : ray.tMin;
    hi = ray.tMax > kMaxT ? kMaxT : ray.tMax;
    tMax0 = ownTMax;
    for (int a = 0; a < 3; ++a) {
      o4[a] = _mm_set1_ps(org[a]);
      inv4[a] = _mm_set1_ps(inv[a]);
      nearOff[a] = 4 * a + (neg[a] ? 12 : 0);
      farOff[a] = 4 * a + (neg[a] ? 0 : 12);
    }
    valid = finite && !zero;
  }
  void Shear() const {
    if (sheared) return;
    w = WatertightRay(r);
    ok[0] = org[w.kx];
    ok[1] = org[w.ky];
    ok[2] = org[w.kz];
    sheared = true;
  }
  // After a hit at t, what can still win is a hit before t, or one at t with a lower id. The
  // brute-force loop tests each triangle against the range its predecessors narrowed, which
  // picks the lowest id among the least t that each triangle has on the ray's own range; a
  // triangle whose t is exactly `t` may fail a range ending at t (its scaled distance can round
  // past t * det) but never one ending a float step later. So the range ends there: what it
  // lets in between is refused by Best::Take, and each t found is the one of the full range.
  void Narrow(float t) {
    const float next = NextUp(t);
    r.tMax = next < tMax0 ? next : tMax0;
    hi = r.tMax > kMaxT ? kMaxT : r.tMax;
  }
};

// The closest hit so far, and the instance whose mesh the walk is in (`current`).
struct Best {
  float t = std::numeric_limits<float>::infinity();
  uint32_t id = hit3::kNoId;
  uint32_t instance = hit3::kNoId;
  uint32_t current = 0;
  float u = 0.0f, v = 0.0f;
  const TriBlock4* block = nullptr;
  int lane = 0;

  // Equal t goes to the lower (instance, id), as the brute-force loop in that order keeps the
  // first.
  bool Take(float tt, uint32_t i, float uu, float vv, const TriBlock4* b, int l, TraceRay& tr) {
    if (!(tt < t || (tt == t && (current < instance || (current == instance && i < id)))))
      return false;
    t = tt;
    id = i;
    instance = current;
    u = uu;
    v = vv;
    block = b;
    lane = l;
    tr.Narrow(tt);
    return true;
  }
};

// ---- Scalar kernels (the reference) ----

inline float MaxNan(float a, float acc) { return a > acc ? a : acc; }  // maxps(a, acc)
inline float MinNan(float a, float acc) { return a < acc ? a : acc; }  // minps(a, acc)

struct ScalarKernels {
  static int Nodes(const BvhNode4& n, const TraceRay& tr, float tNear[4]) {
    int mask = 0;
    for (int k = 0; k < 4; ++k) {
      float tn = tr.r.tMin, tf = tr.r.tMax;
      for (int a = 0; a < 3; ++a) {
        const float nearB = tr.neg[a] ? n.hi[a][k] : n.lo[a][k];
        const float farB = tr.neg[a] ? n.lo[a][k] : n.hi[a][k];
        tn = MaxNan((nearB - tr.org[a]) * tr.inv[a], tn);
        tf = MinNan((farB - tr.org[a]) * tr.inv[a], tf);
      }
      tf = tf + std::fabs(tf) * kFarWiden;
      tNear[k] = tn;
      if (tn <= tf) mask |= 1 << k;
    }
    return mask;
  }

  static void LeafClosest(const TriBlock4* b, uint32_t blocks, TraceRay& tr, Best& best) {
    for (uint32_t k = 0; k < blocks; ++k)
      for (int lane = 0; lane < 4; ++lane) {
        if (b[k].id[lane] == hit3::kNoId) continue;
        if (const std::optional<hit3> h = Intersect(tr.r, tr.w, b[k].Triangle(lane)))
          best.Take(h->t, b[k].id[lane], h->u, h->v, &b[k], lane, tr);
      }
  }

  static bool LeafAny(const TriBlock4* b, uint32_t blocks, const TraceRay& tr) {
    for (uint32_t k = 0; k < blocks; ++k)
      for (int lane = 0; lane < 4; ++lane)
        if (b[k].id[lane] != hit3::kNoId && IntersectP(tr.r, tr.w, b[k].Triangle(lane)))
          return true;
    return false;
  }
};

// ---- SSE2 kernels ----

[[gnu::always_inline]] inline int NodesSse(const BvhNode4& n, const TraceRay& tr, float tNear[4]) {
  const float* base = &n.lo[0][0];
  const __m128 nx = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(base + tr.nearOff[0]), tr.o4[0]), tr.inv4[0]);
  const __m128 ny = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(base + tr.nearOff[1]), tr.o4[1]), tr.inv4[1]);
  const __m128 nz = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(base + tr.nearOff[2]), tr.o4[2]), tr.inv4[2]);
  const __m128 fx = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(base + tr.farOff[0]), tr.o4[0]), tr.inv4[0]);
  const __m128 fy = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(base + tr.farOff[1]), tr.o4[1]), tr.inv4[1]);
  const __m128 fz = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(base + tr.farOff[2]), tr.o4[2]), tr.inv4[2]);
  // The running value second: a NaN slab leaves it as it was.
  const __m128 tn = _mm_max_ps(nz, _mm_max_ps(ny, _mm_max_ps(nx, _mm_set1_ps(tr.r.tMin))));
  __m128 tf = _mm_min_ps(fz, _mm_min_ps(fy, _mm_min_ps(fx, _mm_set1_ps(tr.r.tMax))));
  const __m128 absMask = _mm_castsi128_ps(_mm_set1_epi32(0x7FFFFFFF));
  tf = _mm_add_ps(tf, _mm_mul_ps(_mm_and_ps(tf, absMask), _mm_set1_ps(kFarWiden)));
  _mm_storeu_ps(tNear, tn);
  return _mm_movemask_ps(_mm_cmple_ps(tn, tf));
}

// The float part of the watertight test on four triangles. `hit`: lanes the float test hits
// within [lo, hi] at the time of the test, `special`: lanes the scalar test must decide.
struct Lanes4 {
  __m128 scaledT, det, v, w;
  int hit, special;
};

[[gnu::always_inline]] inline Lanes4 Triangles4(const TriBlock4& b, const TraceRay& tr) {
  const int kx = tr.w.kx, ky = tr.w.ky, kz = tr.w.kz;
  const __m128 ox = _mm_set1_ps(tr.ok[0]), oy = _mm_set1_ps(tr.ok[1]), oz = _mm_set1_ps(tr.ok[2]);
  const __m128 sx = _mm_set1_ps(tr.w.sx), sy = _mm_set1_ps(tr.w.sy), sz = _mm_set1_ps(tr.w.sz);
  __m128 X[3], Y[3], Z[3];
  for (int i = 0; i < 3; ++i) {
    const __m128 z = _mm_sub_ps(_mm_load_ps(b.p[i][kz]), oz);
    X[i] = _mm_sub_ps(_mm_sub_ps(_mm_load_ps(b.p[i][kx]), ox), _mm_mul_ps(sx, z));
    Y[i] = _mm_sub_ps(_mm_sub_ps(_mm_load_ps(b.p[i][ky]), oy), _mm_mul_ps(sy, z));
    Z[i] = z;
  }
  const __m128 U = _mm_sub_ps(_mm_mul_ps(X[2], Y[1]), _mm_mul_ps(Y[2], X[1]));
  const __m128 V = _mm_sub_ps(_mm_mul_ps(X[0], Y[2]), _mm_mul_ps(Y[0], X[2]));
  const __m128 W = _mm_sub_ps(_mm_mul_ps(X[1], Y[0]), _mm_mul_ps(Y[1], X[0]));
  const __m128 zero = _mm_setzero_ps();
  const __m128 onEdge =
      _mm_or_ps(_mm_or_ps(_mm_cmpeq_ps(U, zero), _mm_cmpeq_ps(V, zero)), _mm_cmpeq_ps(W, zero));
  const __m128 nonNeg =
      _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(U, zero), _mm_cmpge_ps(V, zero)), _mm_cmpge_ps(W, zero));
  const __m128 nonPos =
      _mm_and_ps(_mm_and_ps(_mm_cmple_ps(U, zero), _mm_cmple_ps(V, zero)), _mm_cmple_ps(W, zero));
  const __m128 det = _mm_add_ps(_mm_add_ps(U, V), W);
  const __m128 inside = _mm_and_ps(_mm_or_ps(nonNeg, nonPos), _mm_cmpneq_ps(det, zero));
  const __m128 scaledT = _mm_add_ps(
      _mm_add_ps(_mm_mul_ps(U, _mm_mul_ps(sz, Z[0])), _mm_mul_ps(V, _mm_mul_ps(sz, Z[1]))),
      _mm_mul_ps(W, _mm_mul_ps(sz, Z[2])));
  const __m128 signMask = _mm_set1_ps(-0.0f);
  const __m128 inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128 finite = _mm_and_ps(_mm_cmplt_ps(_mm_andnot_ps(signMask, det), inf),
                                   _mm_cmplt_ps(_mm_andnot_ps(signMask, scaledT), inf));
  const __m128 detSign = _mm_and_ps(det, signMask);
  const __m128 absDet = _mm_xor_ps(det, detSign), signedT = _mm_xor_ps(scaledT, detSign);
  const __m128 inRange = _mm_and_ps(_mm_cmpge_ps(signedT, _mm_mul_ps(_mm_set1_ps(tr.lo), absDet)),
                                    _mm_cmple_ps(signedT, _mm_mul_ps(_mm_set1_ps(tr.hi), absDet)));
  Lanes4 out;
  out.special = _mm_movemask_ps(_mm_or_ps(onEdge, _mm_andnot_ps(finite, inside)));
  out.hit = _mm_movemask_ps(_mm_andnot_ps(onEdge, _mm_and_ps(_mm_and_ps(inside, finite), inRange)));
  out.scaledT = scaledT;
  out.det = det;
  out.v = V;
  out.w = W;
  return out;
}

// Hands the lanes of one block to `best` in lane order, which is id order: float hits with the
// scalar test's range check against the range narrowed so far and its quotients, special lanes
// through the scalar test itself. So a leaf's triangles are taken as the brute-force loop takes
// them, one after the other.
[[gnu::always_inline]] inline void TakeLanes(const TriBlock4& b, int hit, int special,
                                             const float* scaledT, const float* det, const float* v,
                                             const float* w, TraceRay& tr, Best& best) {
  for (int lane = 0; lane < 4; ++lane) {
    if (hit & (1 << lane)) {
      const float d = det[lane], absDet = d < 0.0f ? -d : d;
      const float signedT = d < 0.0f ? -scaledT[lane] : scaledT[lane];
      if (!(signedT >= tr.lo * absDet && signedT <= tr.hi * absDet)) continue;
      const float q = scaledT[lane] / d;
      const float t = q < tr.lo ? tr.lo : (q > tr.hi ? tr.hi : q);
      best.Take(t, b.id[lane], v[lane] / d, w[lane] / d, &b, lane, tr);
    } else if (special & (1 << lane)) {
      if (const std::optional<hit3> h = Intersect(tr.r, tr.w, b.Triangle(lane)))
        best.Take(h->t, b.id[lane], h->u, h->v, &b, lane, tr);
    }
  }
}

struct Sse2Kernels {
  static int Nodes(const BvhNode4& n, const TraceRay& tr, float tNear[4]) {
    return NodesSse(n, tr, tNear);
  }

  static void LeafClosest(const TriBlock4* b, uint32_t blocks, TraceRay& tr, Best& best) {
    for (uint32_t k = 0; k < blocks; ++k) {
      const Lanes4 l = Triangles4(b[k], tr);
      if (!(l.hit | l.special)) continue;
      alignas(16) float scaledT[4], det[4], v[4], w[4];
      _mm_store_ps(scaledT, l.scaledT);
      _mm_store_ps(det, l.det);
      _mm_store_ps(v, l.v);
      _mm_store_ps(w, l.w);
      TakeLanes(b[k], l.hit, l.special, scaledT, det, v, w, tr, best);
    }
  }

  static bool LeafAny(const TriBlock4* b, uint32_t blocks, const TraceRay& tr) {
    for (uint32_t k = 0; k < blocks; ++k) {
      const Lanes4 l = Triangles4(b[k], tr);
      if (l.hit) return true;
      for (int lane = 0; lane < 4; ++lane)
        if ((l.special & (1 << lane)) && IntersectP(tr.r, tr.w, b[k].Triangle(lane))) return true;
    }
    return false;
  }
};

// ---- The walk ----

// Calls leaf(ref, tr) for the leaves the ray reaches, nearest box first, skipping boxes that
// begin beyond the closest hit so far (tr.r.tMax, narrowed by the leaves).
template <class K, class Leaf>
inline void WalkClosest(const Bvh4& bvh, TraceRay& tr, Leaf& leaf) {
  struct Entry {
    uint32_t ref;
    float tNear;
  };
  Entry stack[kStackSize];
  int sp = 0;
  uint32_t ref = bvh.root;
  if (ref == kEmptyChild) return;
  for (;;) {
    bool descend = true;
    while (!IsLeaf(ref)) {
      const BvhNode4& n = bvh.nodes[ref];
      float tn[4];
      const int mask = K::Nodes(n, tr, tn);
      if (mask == 0) {
        descend = false;
        break;
      }
      // The children hit, nearest first (equal distances in slot order).
      int order[4], count = 0;
      for (int k = 0; k < 4; ++k) {
        if (!(mask & (1 << k))) continue;
        int j = count++;
        while (j > 0 && tn[order[j - 1]] > tn[k]) {
          order[j] = order[j - 1];
          --j;
        }
        order[j] = k;
      }
      for (int j = count - 1; j >= 1; --j) stack[sp++] = {n.child[order[j]], tn[order[j]]};
      GIMBAL_DCHECK(sp <= kStackSize);
      ref = n.child[order[0]];
    }
    if (descend) leaf(ref, tr);
    // The next node that may still hold something at or before the closest hit.
    for (;;) {
      if (sp == 0) return;
      const Entry e = stack[--sp];
      if (e.tNear <= tr.r.tMax + std::fabs(tr.r.tMax) * kFarWiden) {
        ref = e.ref;
        break;
      }
    }
  }
}

// Whether leaf(ref, tr) is true for a leaf the ray reaches; stops at the first.
template <class K, class Leaf>
inline bool WalkAny(const Bvh4& bvh, const TraceRay& tr, Leaf& leaf) {
  uint32_t stack[kStackSize];
  int sp = 0;
  uint32_t ref = bvh.root;
  if (ref == kEmptyChild) return false;
  for (;;) {
    bool descend = true;
    while (!IsLeaf(ref)) {
      const BvhNode4& n = bvh.nodes[ref];
      float tn[4];
      int mask = K::Nodes(n, tr, tn);
      if (mask == 0) {
        descend = false;
        break;
      }
      // Any order will do: the first child hit goes on, the others wait.
      const int first = __builtin_ctz(unsigned(mask));
      mask &= mask - 1;
      while (mask) {
        stack[sp++] = n.child[__builtin_ctz(unsigned(mask))];
        mask &= mask - 1;
      }
      GIMBAL_DCHECK(sp <= kStackSize);
      ref = n.child[first];
    }
    if (descend && leaf(ref, tr)) return true;
    if (sp == 0) return false;
    ref = stack[--sp];
  }
}

// The leaves of a mesh's tree: blocks of triangles.
template <class K>
struct MeshClosest {
  const Bvh4& bvh;
  Best& best;
  void operator()(uint32_t ref, TraceRay& tr) {
    tr.Shear();
    K::LeafClosest(bvh.blocks.data() + LeafFirst(ref), LeafBlocks(ref), tr, best);
  }
};

template <class K>
struct MeshAny {
  const Bvh4& bvh;
  bool operator()(uint32_t ref, const TraceRay& tr) {
    tr.Shear();
    return K::LeafAny(bvh.blocks.data() + LeafFirst(ref), LeafBlocks(ref), tr);
  }
};

inline ray3 ToObject(const BvhInstance& in, const ray3& r) {
  const float(*m)[3] = in.toObject;
  const point3 o = r.origin, d = r.dir;
  return ray3(point3(o.x * m[0][0] + o.y * m[1][0] + o.z * m[2][0] + m[3][0],
                     o.x * m[0][1] + o.y * m[1][1] + o.z * m[2][1] + m[3][1],
                     o.x * m[0][2] + o.y * m[1][2] + o.z * m[2][2] + m[3][2]),
              point3(d.x * m[0][0] + d.y * m[1][0] + d.z * m[2][0],
                     d.x * m[0][1] + d.y * m[1][1] + d.z * m[2][1],
                     d.x * m[0][2] + d.y * m[1][2] + d.z * m[2][2]),
              r.tMin, r.tMax);
}

// The leaves of the instances' tree: one instance each, its mesh walked in its own space (or in
// the world's for the identity), sharing the closest hit and its range with the world ray.
template <class K>
struct InstanceClosest {
  const BvhInstance* instances;
  Best& best;
  void operator()(uint32_t ref, TraceRay& tr) {
    const uint32_t i = LeafFirst(ref);
    const BvhInstance& in = instances[i];
    best.current = i;
    MeshClosest<K> leaf{*in.mesh, best};
    if (in.identity) {
      WalkClosest<K>(*in.mesh, tr, leaf);
      return;
    }
    TraceRay object(ToObject(in, tr.r), tr.tMax0);
    if (!object.valid) return;
    WalkClosest<K>(*in.mesh, object, leaf);
    tr.r.tMax = object.r.tMax;
    tr.hi = object.hi;
  }
};

template <class K>
struct InstanceAny {
  const BvhInstance* instances;
  bool operator()(uint32_t ref, const TraceRay& tr) {
    const BvhInstance& in = instances[LeafFirst(ref)];
    MeshAny<K> leaf{*in.mesh};
    if (in.identity) return WalkAny<K>(*in.mesh, tr, leaf);
    const TraceRay object(ToObject(in, tr.r));
    return object.valid && WalkAny<K>(*in.mesh, object, leaf);
  }
};

// The queries over one tree of triangles (`instances` null) or over a tree of instances.
template <class K>
inline bool Closest(const Bvh4& bvh, const BvhInstance* instances, const ray3& r, hit3& hit) {
  TraceRay tr(r);
  if (!tr.valid) return false;
  Best best;
  if (instances) {
    InstanceClosest<K> leaf{instances, best};
    WalkClosest<K>(bvh, tr, leaf);
  } else {
    MeshClosest<K> leaf{bvh, best};
    WalkClosest<K>(bvh, tr, leaf);
  }
  if (best.id == hit3::kNoId) return false;
  hit = hit3{};
  hit.t = best.t;
  hit.u = best.u;
  hit.v = best.v;
  hit.primitive = best.id;
  hit.instance = instances ? best.instance : hit3::kNoId;
  const point3 n = best.block->Triangle(best.lane).Normal();
  if (instances && !instances[best.instance].identity) {
    const float(*c)[3] = instances[best.instance].cofactor;
    hit.normal = point3(n.x * c[0][0] + n.y * c[1][0] + n.z * c[2][0],
                        n.x * c[0][1] + n.y * c[1][1] + n.z * c[2][1],
                        n.x * c[0][2] + n.y * c[1][2] + n.z * c[2][2]);
  } else {
    hit.normal = n;
  }
  return true;
}

template <class K>
inline bool Any(const Bvh4& bvh, const BvhInstance* instances, const ray3& r) {
  const TraceRay tr(r);
  if (!tr.valid) return false;
  if (instances) {
    InstanceAny<K> leaf{instances};
    return WalkAny<K>(bvh, tr, leaf);
  }
  MeshAny<K> leaf{bvh};
  return WalkAny<K>(bvh, tr, leaf);
}

}  // namespace gimbal::detail
