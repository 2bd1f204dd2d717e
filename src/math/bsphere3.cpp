// Bounding spheres: Welzl's minimal sphere, Ritter's approximation, merging, ray hits.
#include "gimbal/math/bsphere3.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "finite_t.hpp"

namespace gimbal {
namespace {

struct D3 {
  double x = 0, y = 0, z = 0;
};
D3 operator-(D3 a, D3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
D3 operator+(D3 a, D3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
D3 operator*(D3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double Dot(D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
D3 Cross(D3 a, D3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
D3 ToD3(const point3& p) { return {p.x, p.y, p.z}; }

struct DSphere {
  D3 c;
  double r2 = -1.0;  // negative: empty
};

// Relative slack for containment so that points on the boundary do not trigger
// endless re-solves through rounding.
constexpr double kSlack = 1e-12;

bool Inside(const DSphere& s, D3 p, double scale2) {
  const D3 d = p - s.c;
  return Dot(d, d) <= s.r2 + kSlack * scale2;
}

DSphere From2(D3 a, D3 b) {
  const D3 c = (a + b) * 0.5;
  const D3 d = a - c;
  return {c, Dot(d, d)};
}

// Circumscribed sphere of a triangle; the diameter sphere of the longest side when it is
// (nearly) degenerate.
DSphere From3(D3 a, D3 b, D3 c) {
  const D3 ab = b - a, ac = c - a;
  const D3 n = Cross(ab, ac);
  const double n2 = Dot(n, n);
  if (n2 <= 1e-24 * Dot(ab, ab) * Dot(ac, ac)) {
    DSphere s = From2(a, b), t = From2(a, c), u = From2(b, c);
    if (t.r2 > s.r2) s = t;
    if (u.r2 > s.r2) s = u;
    return s;
  }
  const D3 off = (Cross(n, ab) * Dot(ac, ac) + Cross(ac, n) * Dot(ab, ab)) * (0.5 / n2);
  return {a + off, Dot(off, off)};
}

// Circumscribed sphere of a tetrahedron; the largest face sphere when it is degenerate.
DSphere From4(D3 a, D3 b, D3 c, D3 d) {
  const D3 u = b - a, v = c - a, w = d - a;
  const double det = Dot(u, Cross(v, w));
  const double scale = std::sqrt(Dot(u, u) * Dot(v, v) * Dot(w, w));
  if (std::fabs(det) <= 1e-12 * scale) {
    DSphere best = From3(a, b, c);
    for (const DSphere& s : {From3(a, b, d), From3(a, c, d), From3(b, c, d)})
      if (s.r2 > best.r2) best = s;
    return best;
  }
  const D3 off =
      (Cross(v, w) * Dot(u, u) + Cross(w, u) * Dot(v, v) + Cross(u, v) * Dot(w, w)) * (0.5 / det);
  return {a + off, Dot(off, off)};
}

DSphere FromSupport(const std::array<D3, 4>& s, int n) {
  switch (n) {
    case 0:
      return {};
    case 1:
      return {s[0], 0.0};
    case 2:
      return From2(s[0], s[1]);
    case 3:
      return From3(s[0], s[1], s[2]);
    default:
      return From4(s[0], s[1], s[2], s[3]);
  }
}

// Move-to-front Welzl: recursion depth is bounded by the support size (at most 4).
DSphere Welzl(std::vector<D3>& pts, size_t end, std::array<D3, 4>& support, int ns, double scale2) {
  DSphere s = FromSupport(support, ns);
  if (ns == 4) return s;
  for (size_t i = 0; i < end; ++i) {
    if (s.r2 >= 0.0 && Inside(s, pts[i], scale2)) continue;
    support[ns] = pts[i];
    s = Welzl(pts, i, support, ns + 1, scale2);
    // Move the violating point to the front so later passes meet it early.
    std::rotate(pts.begin(), pts.begin() + static_cast<std::ptrdiff_t>(i),
                pts.begin() + static_cast<std::ptrdiff_t>(i) + 1);
  }
  return s;
}

}  // namespace

bSphere3 bSphere3::Tight(std::span<const point3> points) {
  if (points.empty()) return {};
  std::vector<D3> pts;
  pts.reserve(points.size());
  double scale2 = 0.0;
  for (const point3& p : points) {
    pts.push_back(ToD3(p));
    scale2 = std::max(scale2, Dot(pts.back(), pts.back()));
  }
  // A fixed-seed shuffle gives the expected linear running time on any input order.
  uint64_t state = 0x9E3779B97F4A7C15ull;
  for (size_t i = pts.size(); i > 1; --i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    std::swap(pts[i - 1], pts[(state >> 33) % i]);
  }
  std::array<D3, 4> support;
  const DSphere s = Welzl(pts, pts.size(), support, 0, scale2 + 1.0);
  bSphere3 out(
      static_cast<float>(std::sqrt(std::max(s.r2, 0.0))),
      point3(static_cast<float>(s.c.x), static_cast<float>(s.c.y), static_cast<float>(s.c.z)));
  // Rounding the centre to float can leave boundary points a hair outside: grow to cover.
  float r2 = out.radius * out.radius;
  for (const point3& p : points) r2 = std::max(r2, DistanceSquared(p, out.loc));
  out.radius = std::sqrt(r2);
  return out;
}

bSphere3 bSphere3::Ritter(std::span<const point3> points) {
  if (points.empty()) return {};
  auto farthest = [&](const point3& from) {
    const point3* best = &points[0];
    float bestD = -1.0f;
    for (const point3& p : points) {
      const float d = DistanceSquared(p, from);
      if (d > bestD) {
        bestD = d;
        best = &p;
      }
    }
    return *best;
  };
  const point3 a = farthest(points[0]);
  const point3 b = farthest(a);
  bSphere3 s(0.5f * Distance(a, b), (a + b) * 0.5f);
  for (const point3& p : points) {
    const float d = Distance(p, s.loc);
    if (d > s.radius) {
      const float r = 0.5f * (s.radius + d);
      s.loc = s.loc + (p - s.loc) * ((r - s.radius) / d);
      s.radius = r;
    }
  }
  // Float drift in the incremental update: make sure every point is covered.
  float r2 = s.radius * s.radius;
  for (const point3& p : points) r2 = std::max(r2, DistanceSquared(p, s.loc));
  s.radius = std::sqrt(r2);
  return s;
}

bSphere3 bSphere3::Merge(const bSphere3& a, const bSphere3& b) {
  const point3 d = b.loc - a.loc;
  const float dist = d.Mag();
  if (dist + b.radius <= a.radius) return a;
  if (dist + a.radius <= b.radius) return b;
  const float r = 0.5f * (dist + a.radius + b.radius);
  const point3 c = a.loc + d * ((r - a.radius) / dist);
  return {r, c};
}

std::optional<float> bSphere3::IntersectRay(const ray3& r) const {
  // Solve a t^2 + 2 b t + c = 0 for |o + t d - loc| = R, in the numerically stable form.
  const point3 oc = r.origin - loc;
  const float a = r.dir * r.dir;
  if (!(a > 0.0f)) return std::nullopt;
  const float b = oc * r.dir;
  // Discriminant via |oc x d|^2 to avoid cancellation for distant spheres.
  const float disc = a * radius * radius - (oc ^ r.dir).MagSquared();
  if (disc < 0.0f) return std::nullopt;
  const float sq = std::sqrt(disc);
  const float q = b > 0.0f ? -(b + sq) : -(b - sq);
  const float c = oc * oc - radius * radius;
  float t0 = q / a, t1 = q != 0.0f ? c / q : t0;
  if (t0 > t1) std::swap(t0, t1);
  if (r.InRange(t0)) return t0;
  if (r.InRange(t1)) return t1;
  return std::nullopt;
}

std::optional<hit3> Intersect(const ray3& r, const bSphere3& s) {
  const std::optional<float> t = detail::FiniteT(s.IntersectRay(r));
  if (!t) return std::nullopt;
  hit3 h;
  h.t = *t;
  h.normal = r.At(*t) - s.loc;
  return h;
}

bool IntersectP(const ray3& r, const bSphere3& s) {
  return detail::FiniteT(s.IntersectRay(r)).has_value();
}

}  // namespace gimbal
