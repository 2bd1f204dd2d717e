// The watertight ray/triangle test (Woop, Benthin and Wald 2013), written from the paper's
// description.
#include "gimbal/math/triangle3.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

// A float edge function a * b - c * d that is not 0 has the right sign only when both products
// are rounded before the subtraction (rounding is monotonic). A fused multiply-add, which a
// compiler may contract this into where FMA is available (-mfma, -march=haswell), rounds once
// and can give both triangles of an edge the wrong sign. The default x86-64 build has no FMA;
// these keep it so for any target.
#if defined(__clang__)
#pragma clang fp contract(off)
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

namespace gimbal {

WatertightRay::WatertightRay(const ray3& r) {
  const float ax = std::fabs(r.dir.x), ay = std::fabs(r.dir.y), az = std::fabs(r.dir.z);
  kz = ax >= ay && ax >= az ? 0 : (ay >= az ? 1 : 2);
  kx = kz == 2 ? 0 : kz + 1;
  ky = kx == 2 ? 0 : kx + 1;
  const float dz = r.dir[kz];
  if (dz < 0.0f) std::swap(kx, ky);
  sx = r.dir[kx] / dz;
  sy = r.dir[ky] / dz;
  sz = 1.0f / dz;
  if (!(std::isfinite(sx) && std::isfinite(sy) && std::isfinite(sz) && sz != 0.0f)) {
    sx = sy = sz = std::numeric_limits<float>::quiet_NaN();
  }
}

namespace {

constexpr float kMaxT = std::numeric_limits<float>::max();

// A vertex relative to the ray's origin, permuted and sheared so that the ray is the +z axis
// through (0, 0). z is left unscaled: the test needs sz * z only after the edge functions.
struct Sheared {
  float x, y, z;
};

// Inlined into both tests: it runs three times a triangle, the most of a ray query's work. The
// axes are picked from an array (an indexed load), not point3's branching operator[].
[[gnu::always_inline]] inline Sheared Shear(const point3& p, const ray3& r,
                                            const WatertightRay& w) {
  const float q[3] = {p.x - r.origin.x, p.y - r.origin.y, p.z - r.origin.z};
  const float z = q[w.kz];
  return {q[w.kx] - w.sx * z, q[w.ky] - w.sy * z, z};
}

struct Found {
  float t, u, v;
};

enum class Outcome { kMiss, kHit, kOverflow };

// The test after the edge functions U, V, W (the weights of a, b and c scaled by det), in float
// or in double.
template <bool kRecord, typename S>
Outcome Finish(S u, S v, S w, const Sheared& a, const Sheared& b, const Sheared& c, const ray3& r,
               const WatertightRay& wr, Found* found) {
  // Inside or on the boundary when no two have opposite signs; a NaN fails both.
  const bool allNonNegative = u >= S(0) && v >= S(0) && w >= S(0);
  const bool allNonPositive = u <= S(0) && v <= S(0) && w <= S(0);
  if (!(allNonNegative || allNonPositive)) return Outcome::kMiss;
  const S det = u + v + w;
  if (det == S(0)) return Outcome::kMiss;  // no area seen along the ray
  const S sz = S(wr.sz);
  const S scaledT = u * (sz * S(a.z)) + v * (sz * S(b.z)) + w * (sz * S(c.z));
  // Coordinates beyond about 1e12 can overflow float here; double holds them (and an infinite
  // input stays infinite there, so it misses).
  if (!(std::isfinite(det) && std::isfinite(scaledT)))
    return std::is_same_v<S, float> ? Outcome::kOverflow : Outcome::kMiss;
  // t = scaledT / det within the range, compared before dividing, with det's sign taken out. The
  // range is kept within float's so that the quotient is finite; a NaN end passes nothing.
  const float lo = r.tMin < -kMaxT ? -kMaxT : r.tMin;
  const float hi = r.tMax > kMaxT ? kMaxT : r.tMax;
  const S absDet = det < S(0) ? -det : det;
  const S signedT = det < S(0) ? -scaledT : scaledT;
  if (!(signedT >= S(lo) * absDet && signedT <= S(hi) * absDet)) return Outcome::kMiss;
  if constexpr (kRecord) {
    // The scaled test passed, so the quotient is in range up to its rounding: clamp that away.
    const float t = static_cast<float>(scaledT / det);
    found->t = t < lo ? lo : (t > hi ? hi : t);
    found->u = static_cast<float>(v / det);
    found->v = static_cast<float>(w / det);
  }
  return Outcome::kHit;
}

// Collinear vertices, or a repeated one: (b - a) ^ (c - a) is 0. In double, where tiny triangles
// keep their area. The sheared frame's rounding gives such a triangle a sliver of area that rays
// aimed along it would hit; pbrt rejects these too.
bool Degenerate(const triangle3& t) {
  using D = double;
  const D ux = D(t.b.x) - D(t.a.x), uy = D(t.b.y) - D(t.a.y), uz = D(t.b.z) - D(t.a.z);
  const D vx = D(t.c.x) - D(t.a.x), vy = D(t.c.y) - D(t.a.y), vz = D(t.c.z) - D(t.a.z);
  return uy * vz - uz * vy == 0.0 && uz * vx - ux * vz == 0.0 && ux * vy - uy * vx == 0.0;
}

template <bool kRecord>
bool Hit(const ray3& r, const WatertightRay& wr, const triangle3& tri, Found* found) {
  const Sheared a = Shear(tri.a, r, wr), b = Shear(tri.b, r, wr), c = Shear(tri.c, r, wr);
  // Each edge function is the signed double area of the ray's point (the origin here) with one
  // edge: U with b -> c, V with c -> a, W with a -> b.
  const float u = c.x * b.y - c.y * b.x;
  const float v = a.x * c.y - a.y * c.x;
  const float w = b.x * a.y - b.y * a.x;
  if (u != 0.0f && v != 0.0f && w != 0.0f) {
    const Outcome outcome = Finish<kRecord, float>(u, v, w, a, b, c, r, wr, found);
    if (outcome != Outcome::kOverflow) return outcome == Outcome::kHit;
  }
  // On an edge in float, or rounded there (or overflowed): the products of two floats are exact
  // in double, so the differences carry the exact signs. The rest of the test stays in double,
  // so that edge functions below float's range (tiny triangles) keep their values.
  using D = double;
  const D ud = D(c.x) * D(b.y) - D(c.y) * D(b.x);
  const D vd = D(a.x) * D(c.y) - D(a.y) * D(c.x);
  const D wd = D(b.x) * D(a.y) - D(b.y) * D(a.x);
  return Finish<kRecord, D>(ud, vd, wd, a, b, c, r, wr, found) == Outcome::kHit;
}

// The candidate hits are few, so the degeneracy check waits for one.
template <bool kRecord>
bool Test(const ray3& r, const WatertightRay& wr, const triangle3& tri, Found* found) {
  return Hit<kRecord>(r, wr, tri, found) && !Degenerate(tri);
}

}  // namespace

std::optional<hit3> Intersect(const ray3& r, const WatertightRay& w, const triangle3& tri) {
  Found found{};
  if (!Test<true>(r, w, tri, &found)) return std::nullopt;
  hit3 h;
  h.t = found.t;
  h.u = found.u;
  h.v = found.v;
  h.normal = tri.Normal();
  return h;
}

bool IntersectP(const ray3& r, const WatertightRay& w, const triangle3& tri) {
  return Test<false>(r, w, tri, nullptr);
}

point3 ClosestPoint(const triangle3& tri, const point3& p) {
  const point3 ab = tri.b - tri.a, ac = tri.c - tri.a, ap = p - tri.a;
  const float d1 = ab * ap, d2 = ac * ap;
  if (d1 <= 0.0f && d2 <= 0.0f) return tri.a;  // corner a
  const point3 bp = p - tri.b;
  const float d3 = ab * bp, d4 = ac * bp;
  if (d3 >= 0.0f && d4 <= d3) return tri.b;  // corner b
  const point3 cp = p - tri.c;
  const float d5 = ab * cp, d6 = ac * cp;
  if (d6 >= 0.0f && d5 <= d6) return tri.c;  // corner c
  // Edge regions: the barycentric weight opposite the edge is <= 0 and p projects inside it.
  // A denominator of 0 (a zero-length edge) cannot reach these tests: its corner won above.
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0f && d1 >= 0.0f && d3 <= 0.0f) return tri.a + ab * (d1 / (d1 - d3));
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0f && d2 >= 0.0f && d6 <= 0.0f) return tri.a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0.0f && d4 - d3 >= 0.0f && d5 - d6 >= 0.0f)
    return tri.b + (tri.c - tri.b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const float sum = va + vb + vc;
  if (!(sum > 0.0f) || !std::isfinite(sum)) {
    // Collinear or overflowing: the nearest of the three edges' nearest points.
    auto onSegment = [&](const point3& s0, const point3& s1) {
      const point3 e = s1 - s0;
      const float len2 = e.MagSquared();
      const float t = len2 > 0.0f ? std::clamp(((p - s0) * e) / len2, 0.0f, 1.0f) : 0.0f;
      return s0 + e * t;
    };
    point3 best = onSegment(tri.a, tri.b);
    for (const point3& q : {onSegment(tri.b, tri.c), onSegment(tri.c, tri.a)})
      if ((q - p).MagSquared() < (best - p).MagSquared()) best = q;
    return best;
  }
  return tri.a + ab * (vb / sum) + ac * (vc / sum);  // the face
}

}  // namespace gimbal
