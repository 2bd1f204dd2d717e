// Swept spheres and the slide move against an independent double-precision brute force.
//
// The reference (below, written for the test) knows nothing of the tracer: it makes each solid
// brush's corners as the feasible intersections of every three of its planes, its edges as the
// corner pairs sharing two planes, and finds a sweep's first contact with every brush of the
// level (no tree) in closed form: the first root over the faces pushed out by the radius (with
// the foot on the face), the edges' cylinders and the corners' balls. That closed form is
// itself checked against bisection on the exact point-to-polytope distance (convex along a
// line) on a sample of sweeps.
#include "gimbal/collide/brush_trace.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "gimbal/io/quake3.hpp"

namespace gimbal {
namespace {

// Under the sanitizers (several times slower) the random tests run fewer cases; the count is
// printed.
#if defined(__SANITIZE_ADDRESS__)
#define GIMBAL_COLLIDE_SANITIZED 1
constexpr int kSweepsPerLevel = 50'000;
constexpr int kSlideMoves = 1'000;
#else
#define GIMBAL_COLLIDE_SANITIZED 0
constexpr int kSweepsPerLevel = 100'000;
constexpr int kSlideMoves = 4'000;
#endif

const std::string kMaps = GIMBAL_DATA_DIR "/usr/share/games/openarena/baseoa/pak1-maps.pk3";

struct V {
  double x = 0, y = 0, z = 0;
};
V operator+(V a, V b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V operator-(V a, V b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V operator*(double s, V a) { return {s * a.x, s * a.y, s * a.z}; }
double Dot(V a, V b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V Cross(V a, V b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double Len(V a) { return std::sqrt(Dot(a, a)); }
V FromP(const point3& p) { return {p.x, p.y, p.z}; }

constexpr double kInf = std::numeric_limits<double>::infinity();

// A convex polytope: the back sides of its planes, with its corners and edges.
struct RefBrush {
  std::vector<V> n;
  std::vector<double> d;
  std::vector<V> corners;
  std::vector<std::array<V, 2>> edges;
  V lo{kInf, kInf, kInf}, hi{-kInf, -kInf, -kInf};

  double At(size_t i, V p) const { return Dot(n[i], p) + d[i]; }
  bool Inside(V p, double tol, size_t skip = SIZE_MAX) const {
    for (size_t i = 0; i < n.size(); ++i)
      if (i != skip && At(i, p) > tol) return false;
    return true;
  }

  // Corners: every three planes meeting in one point inside all the others.
  void Finish() {
    std::vector<std::vector<size_t>> on;
    const size_t m = n.size();
    for (size_t i = 0; i < m; ++i)
      for (size_t j = i + 1; j < m; ++j)
        for (size_t k = j + 1; k < m; ++k) {
          const V jk = Cross(n[j], n[k]), ki = Cross(n[k], n[i]), ij = Cross(n[i], n[j]);
          const double det = Dot(n[i], jk);
          if (std::fabs(det) < 1e-9) continue;
          const V p = (1.0 / det) * ((-d[i]) * jk + (-d[j]) * ki + (-d[k]) * ij);
          if (!Inside(p, 1e-5)) continue;
          bool dup = false;
          for (const V& c : corners) dup = dup || Len(c - p) < 1e-4;
          if (!dup) corners.push_back(p);
        }
    for (const V& c : corners) {
      std::vector<size_t> planes;
      for (size_t i = 0; i < m; ++i)
        if (std::fabs(At(i, c)) < 1e-3) planes.push_back(i);
      on.push_back(planes);
      lo = {std::min(lo.x, c.x), std::min(lo.y, c.y), std::min(lo.z, c.z)};
      hi = {std::max(hi.x, c.x), std::max(hi.y, c.y), std::max(hi.z, c.z)};
    }
    for (size_t a = 0; a < corners.size(); ++a)
      for (size_t b = a + 1; b < corners.size(); ++b) {
        // Two shared planes that are not parallel make a line: an edge of the polytope.
        std::vector<size_t> shared;
        for (size_t i : on[a])
          if (std::find(on[b].begin(), on[b].end(), i) != on[b].end()) shared.push_back(i);
        bool edge = false;
        for (size_t x = 0; x < shared.size() && !edge; ++x)
          for (size_t y = x + 1; y < shared.size() && !edge; ++y)
            edge = Len(Cross(n[shared[x]], n[shared[y]])) > 1e-6;
        if (edge) edges.push_back({corners[a], corners[b]});
      }
  }

  // Signed distance from p (negative inside) and the outward direction at the nearest point.
  std::pair<double, V> Distance(V p) const {
    double worst = -kInf;
    size_t wi = 0;
    for (size_t i = 0; i < n.size(); ++i)
      if (At(i, p) > worst) worst = At(i, p), wi = i;
    if (worst <= 0) return {worst, n[wi]};
    double best = kInf;
    V dir;
    auto consider = [&](V q) {
      if (Len(p - q) < best) best = Len(p - q), dir = p - q;
    };
    for (size_t i = 0; i < n.size(); ++i) {
      const V q = p - At(i, p) * n[i];
      if (Inside(q, 1e-7)) consider(q);
    }
    for (const auto& e : edges) {
      const V u = e[1] - e[0];
      consider(e[0] + std::clamp(Dot(p - e[0], u) / Dot(u, u), 0.0, 1.0) * u);
    }
    for (const V& c : corners) consider(c);
    return {best, best > 0 ? (1.0 / best) * dir : n[wi]};
  }
};

struct RefContact {
  double t = kInf;
  V normal;
  double s0 = kInf;  // signed distance at the start
  int feature = -1;  // 0 a face, 1 an edge, 2 a corner
};

// The first t in [0, 1] where the sphere of radius r, centre a + t D, touches the brush.
RefContact ClosedForm(const RefBrush& b, V a, V D, double r) {
  RefContact c;
  c.s0 = b.Distance(a).first;
  if (c.s0 <= r) {
    c.t = 0;
    c.normal = b.Distance(a).second;
    return c;
  }
  auto take = [&](double t, V normal, int feature) {
    if (t >= 0 && t <= 1 && t < c.t) c.t = t, c.normal = normal, c.feature = feature;
  };
  for (size_t i = 0; i < b.n.size(); ++i) {
    const double den = Dot(b.n[i], D);
    if (den >= 0) continue;
    const double t = (r - b.At(i, a)) / den;
    if (b.Inside(a + t * D - r * b.n[i], 1e-6, i)) take(t, b.n[i], 0);
  }
  if (r > 0) {
    for (const auto& e : b.edges) {
      // |w(t) - (w(t) . u) u|^2 = r^2 with w = centre - e0, u the unit edge direction.
      const V u = (1.0 / Len(e[1] - e[0])) * (e[1] - e[0]);
      const V w0 = a - e[0];
      const V pw = w0 - Dot(w0, u) * u, pd = D - Dot(D, u) * u;
      const double A = Dot(pd, pd), B = 2 * Dot(pw, pd), C = Dot(pw, pw) - r * r;
      if (A < 1e-12) continue;
      const double disc = B * B - 4 * A * C;
      if (disc < 0) continue;
      const double t = (-B - std::sqrt(disc)) / (2 * A);
      const V at = a + t * D;
      const double s = Dot(at - e[0], u);
      if (s < 0 || s > Len(e[1] - e[0])) continue;
      take(t, (1.0 / r) * (at - (e[0] + s * u)), 1);
    }
    for (const V& k : b.corners) {
      const V w = a - k;
      const double A = Dot(D, D), B = 2 * Dot(w, D), C = Dot(w, w) - r * r;
      if (A == 0) continue;
      const double disc = B * B - 4 * A * C;
      if (disc < 0) continue;
      const double t = (-B - std::sqrt(disc)) / (2 * A);
      take(t, (1.0 / r) * (a + t * D - k), 2);
    }
  }
  return c;
}

// Whether the segment a + t D, t in [0, 1], reaches deeper than -depth (depth <= 0) into the
// brush: a ray clipped by the planes moved in by |depth|.
bool RayEnters(const RefBrush& b, V a, V D, double depth) {
  double t0 = 0, t1 = 1;
  for (size_t i = 0; i < b.n.size(); ++i) {
    const double s = b.At(i, a) - depth, den = Dot(b.n[i], D);
    if (den == 0) {
      if (s >= 0) return false;
      continue;
    }
    const double t = -s / den;
    if (den < 0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    if (t0 >= t1) return false;
  }
  return true;
}

// The same by bisection on the exact distance: f(t) = dist(centre(t), brush) is convex in t.
double Bisection(const RefBrush& b, V a, V D, double r) {
  auto f = [&](double t) { return b.Distance(a + t * D).first; };
  if (f(0) <= r) return 0;
  double lo = 0, hi = 1;
  for (int i = 0; i < 200; ++i) {  // golden-section search for the minimum
    const double m1 = lo + (hi - lo) * 0.381966, m2 = hi - (hi - lo) * 0.381966;
    if (f(m1) < f(m2))
      hi = m2;
    else
      lo = m1;
  }
  const double tMin = 0.5 * (lo + hi);
  if (f(tMin) > r) return kInf;
  lo = 0, hi = tMin;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > r ? lo : hi) = mid;
  }
  return hi;
}

struct RefWorld {
  std::vector<RefBrush> brushes;

  explicit RefWorld(const Scene& s, bool patches) {
    const BrushWorld& w = s.collision;
    for (const Brush& br : w.brushes) {
      if ((br.contents & (0x1u | 0x10000u)) == 0) continue;
      RefBrush b;
      for (uint32_t i = br.firstSide; i < br.firstSide + br.sideCount; ++i) {
        const plane3& p = w.planes[w.sides[i].plane];
        const double len = Len(FromP(p.n));  // float normals are unit to about 1e-7
        b.n.push_back((1.0 / len) * FromP(p.n));
        b.d.push_back(p.d / len);
      }
      b.Finish();
      if (b.corners.size() >= 4) brushes.push_back(std::move(b));
    }
    if (!patches) return;
    const auto& pos = s.meshes[static_cast<size_t>(w.patchMesh)].positions;
    for (size_t i = 0; i + 2 < w.patchIndices.size(); i += 3) {
      // A triangle: its plane both ways, and the three planes through its edges upright.
      const V v[3] = {FromP(pos[w.patchIndices[i]]), FromP(pos[w.patchIndices[i + 1]]),
                      FromP(pos[w.patchIndices[i + 2]])};
      V nn = Cross(v[1] - v[0], v[2] - v[0]);
      if (Len(nn) < 1e-9) continue;
      nn = (1.0 / Len(nn)) * nn;
      RefBrush b;
      b.n = {nn, -1.0 * nn};
      b.d = {-Dot(nn, v[0]), Dot(nn, v[0])};
      for (int k = 0; k < 3; ++k) {
        V e = Cross(nn, v[(k + 1) % 3] - v[k]);
        e = (1.0 / Len(e)) * e;
        if (Dot(e, v[(k + 2) % 3] - v[k]) > 0) e = -1.0 * e;
        b.n.push_back(e);
        b.d.push_back(-Dot(e, v[k]));
      }
      for (const V& c : v) b.corners.push_back(c);
      for (int k = 0; k < 3; ++k) b.edges.push_back({v[k], v[(k + 1) % 3]});
      for (const V& c : v) {
        b.lo = {std::min(b.lo.x, c.x), std::min(b.lo.y, c.y), std::min(b.lo.z, c.z)};
        b.hi = {std::max(b.hi.x, c.x), std::max(b.hi.y, c.y), std::max(b.hi.z, c.z)};
      }
      brushes.push_back(std::move(b));
    }
  }

  // Brushes whose box the swept sphere's box meets.
  template <typename F>
  void Near(V a, V D, double r, F&& f) const {
    const V lo = {std::min(a.x, a.x + D.x) - r - 1, std::min(a.y, a.y + D.y) - r - 1,
                  std::min(a.z, a.z + D.z) - r - 1};
    const V hi = {std::max(a.x, a.x + D.x) + r + 1, std::max(a.y, a.y + D.y) + r + 1,
                  std::max(a.z, a.z + D.z) + r + 1};
    for (const RefBrush& b : brushes)
      if (b.lo.x <= hi.x && b.hi.x >= lo.x && b.lo.y <= hi.y && b.hi.y >= lo.y && b.lo.z <= hi.z &&
          b.hi.z >= lo.z)
        f(b);
  }
  double MinDistance(V p, double r) const {
    double m = kInf;
    Near(p, {}, r, [&](const RefBrush& b) { m = std::min(m, b.Distance(p).first); });
    return m;
  }
};

struct Level {
  Scene scene;
  bool ok = false;
};

const Level& LoadLevel(const std::string& map) {
  static std::map<std::string, Level> cache;
  Level& l = cache[map];
  if (!l.ok && std::filesystem::exists(kMaps)) {
    Quake3Options o;
    o.loadTextures = false;
    o.patchLevel = 4;
    l.scene = LoadQuake3(kMaps + ":maps/" + map, o);
    l.ok = true;
  }
  return l;
}

#define REQUIRE_LEVEL(l) \
  if (!(l).ok) GTEST_SKIP() << "run scripts/fetch-data for " << kMaps

struct Sweep {
  point3 a, b;
  float r;
};

// Random sweeps: half from anywhere in the level's box, half near its spawn points (in the
// rooms), any direction, up to 512 units long, a quarter of them rays.
std::vector<Sweep> RandomSweeps(const Scene& s, int count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const aabb3 box = s.Bounds();
  std::vector<Sweep> out;
  for (int i = 0; i < count; ++i) {
    Sweep w;
    if (i % 2 == 0 || s.cameras.empty()) {
      w.a = {box.min.x + u(rng) * (box.max.x - box.min.x),
             box.min.y + u(rng) * (box.max.y - box.min.y),
             box.min.z + u(rng) * (box.max.z - box.min.z)};
    } else {
      const Camera& c = s.cameras[static_cast<size_t>(i / 2) % s.cameras.size()];
      w.a = c.eye + point3(u(rng) - 0.5f, u(rng) - 0.5f, u(rng) - 0.5f) * 128.0f;
    }
    point3 dir;
    do {
      dir = {2 * u(rng) - 1, 2 * u(rng) - 1, 2 * u(rng) - 1};
    } while (dir.MagSquared() > 1 || dir.MagSquared() < 1e-4f);
    // One in eight along an axis: parallel to most brush faces (and, from a start on an integer
    // coordinate, often exactly the radius from one).
    if (i % 8 == 3) {
      const int axis = static_cast<int>(u(rng) * 3) % 3;
      dir = {axis == 0 ? 1.0f : 0.0f, axis == 1 ? 1.0f : 0.0f, axis == 2 ? 1.0f : 0.0f};
      if (u(rng) < 0.5f) dir = -dir;
      w.a = {std::round(w.a.x), std::round(w.a.y), std::round(w.a.z)};
    }
    w.b = w.a + dir.Normalized() * (u(rng) * 512.0f);
    w.r = i % 4 == 0 ? 0.0f : 1.0f + u(rng) * 39.0f;
    out.push_back(w);
  }
  return out;
}

struct Agreement {
  int compared = 0, hits = 0, solid = 0, skipped = 0, normals = 0, grazing = 0;
  int features[3] = {0, 0, 0};  // contacts on faces, edges, corners
};

// The tracer's sweep against the reference's first contact over every brush.
void Compare(const BrushTracer& tracer, const RefWorld& ref, const Sweep& w, Agreement& agr) {
  const V a = FromP(w.a), D = FromP(w.b) - a;
  const double r = w.r, len = Len(D);
  RefContact best, second;
  double minS0 = kInf;
  ref.Near(a, D, r, [&](const RefBrush& b) {
    const RefContact c = ClosedForm(b, a, D, r);
    minS0 = std::min(minS0, c.s0);
    if (c.t < best.t) {
      second = best;
      best = c;
    } else if (c.t < second.t) {
      second = c;
    }
  });
  const SweepHit h = tracer.Sweep(w.a, w.b, w.r);
  const double solidAt = r - kSweepSkin;
  // Within a hair of the boundaries between outcomes, either is right.
  if (std::fabs(minS0 - solidAt) < 1e-3 || (minS0 >= solidAt && minS0 <= r + 1e-3) ||
      std::fabs(best.t - 1) * len < 1e-3) {
    ++agr.skipped;
    return;
  }
  ++agr.compared;
  if (minS0 < solidAt) {
    ++agr.solid;
    ASSERT_TRUE(h.startSolid) << "start " << w.a.x << " " << w.a.y << " " << w.a.z << " r " << r;
    ASSERT_EQ(h.fraction, 0.0f);
    return;
  }
  ASSERT_FALSE(h.startSolid) << "start " << w.a.x << " " << w.a.y << " " << w.a.z << " r " << r
                             << " s0 " << minS0;
  if (best.t > 1) {
    ASSERT_FALSE(h.hit) << "from " << w.a.x << " " << w.a.y << " " << w.a.z << " to " << w.b.x
                        << " " << w.b.y << " " << w.b.z << " r " << r << " t " << h.touchFraction;
    ASSERT_EQ(h.fraction, 1.0f);
    ASSERT_EQ(h.normal.MagSquared(), 0.0f);
    return;
  }
  ++agr.hits;
  if (best.feature >= 0) ++agr.features[best.feature];
  ASSERT_TRUE(h.hit) << "from " << w.a.x << " " << w.a.y << " " << w.a.z << " to " << w.b.x << " "
                     << w.b.y << " " << w.b.z << " r " << r << " ref t " << best.t;
  // The same contact: within 1e-3 along the sweep, or (grazing, where a tiny error in the
  // distance moves the contact far along the sweep) a centre within 1e-3 of touching.
  if (std::fabs(h.touchFraction - best.t) * len > 1e-3) {
    const double d = ref.MinDistance(a + h.touchFraction * D, r);
    ASSERT_NEAR(d, r, 1e-3) << "from " << w.a.x << " " << w.a.y << " " << w.a.z << " to " << w.b.x
                            << " " << w.b.y << " " << w.b.z << " r " << r << " t "
                            << h.touchFraction * len << " ref " << best.t * len;
    ++agr.grazing;
  }
  // Stopped short of the contact, by at most 0.25 along the sweep.
  ASSERT_LE(h.fraction, h.touchFraction);
  ASSERT_LE((h.touchFraction - h.fraction) * len, 0.25 + 1e-4);
  const V at = a + static_cast<double>(h.fraction) * D;
  ASSERT_LT(Len(FromP(h.point) - at), 1e-2);
  // Not in solid where it stopped, and at most 0.25 short of touching.
  const double gap = ref.MinDistance(FromP(h.point), r) - r;
  ASSERT_GE(gap, -kSweepSkin);
  ASSERT_LE(gap, 0.25 + 1e-2);
  if ((second.t - best.t) * len > 1e-2) {
    ++agr.normals;
    const V n = FromP(h.normal);
    ASSERT_GT(Dot(n, best.normal), 0.999)
        << "normal " << n.x << " " << n.y << " " << n.z << " ref " << best.normal.x << " "
        << best.normal.y << " " << best.normal.z;
  }
}

void CompareLevel(const std::string& map, uint32_t seed) {
  const Level& l = LoadLevel(map);
  REQUIRE_LEVEL(l);
  const BrushTracer tracer(l.scene, CollideWorld::Brushes);
  const RefWorld ref(l.scene, false);
  EXPECT_EQ(tracer.Stats().solidBrushes, ref.brushes.size());
  Agreement agr;
  for (const Sweep& w : RandomSweeps(l.scene, kSweepsPerLevel, seed)) {
    Compare(tracer, ref, w, agr);
    if (testing::Test::HasFatalFailure()) return;
  }
  std::printf(
      "%s: %d sweeps (sanitized build: %d), %d compared (%d start solid, %d hits: %d on faces, "
      "%d on edges, %d on corners; %d normals, %d grazing), %d within a hair of a boundary\n",
      map.c_str(), kSweepsPerLevel, GIMBAL_COLLIDE_SANITIZED, agr.compared, agr.solid, agr.hits,
      agr.features[0], agr.features[1], agr.features[2], agr.normals, agr.grazing, agr.skipped);
  // Edges and corners are a real share of the contacts (the pushed-out planes alone would get
  // them wrong).
  EXPECT_GT(agr.features[1], agr.hits / 50);
  EXPECT_GT(agr.features[2], agr.hits / 2000);
  EXPECT_GT(agr.hits, kSweepsPerLevel / 10);
  EXPECT_GT(agr.solid, kSweepsPerLevel / 20);
  EXPECT_LT(agr.skipped, kSweepsPerLevel / 100);
}

TEST(BrushTrace, CtfInyardAgreesWithBruteForce) { CompareLevel("ctf_inyard.bsp", 1); }
TEST(BrushTrace, OaSpirit3AgreesWithBruteForce) { CompareLevel("oa_spirit3.bsp", 2); }

TEST(BrushTrace, PatchesAgreeWithBruteForce) {
  const Level& l = LoadLevel("ctf_inyard.bsp");
  REQUIRE_LEVEL(l);
  const BrushTracer tracer(l.scene, CollideWorld::All);
  const RefWorld ref(l.scene, true);
  EXPECT_GT(tracer.Stats().patchTriangles, 1000u);
  EXPECT_EQ(tracer.Stats().solidBrushes + tracer.Stats().patchTriangles, ref.brushes.size());
  Agreement agr;
  for (const Sweep& w : RandomSweeps(l.scene, kSweepsPerLevel / 5, 3)) {
    Compare(tracer, ref, w, agr);
    if (HasFatalFailure()) return;
  }
  std::printf("patches: %d sweeps, %d compared, %d hits\n", kSweepsPerLevel / 5, agr.compared,
              agr.hits);
}

// One tracer, two threads at once: each thread's scratch is its own, the answers the same.
TEST(BrushTrace, ThreadsShareOneTracer) {
  const Level& l = LoadLevel("ctf_inyard.bsp");
  REQUIRE_LEVEL(l);
  const BrushTracer tracer(l.scene);
  const std::vector<Sweep> sweeps = RandomSweeps(l.scene, 20'000, 9);
  auto run = [&](std::vector<SweepHit>& out) {
    for (const Sweep& w : sweeps) out.push_back(tracer.Sweep(w.a, w.b, w.r));
  };
  std::vector<SweepHit> alone, first, second;
  run(alone);
  std::thread a([&] { run(first); }), b([&] { run(second); });
  a.join();
  b.join();
  ASSERT_EQ(first.size(), alone.size());
  ASSERT_EQ(second.size(), alone.size());
  for (size_t i = 0; i < alone.size(); ++i) {
    for (const auto* other : {&first, &second}) {
      const SweepHit& h = (*other)[i];
      ASSERT_EQ(h.hit, alone[i].hit) << i;
      ASSERT_EQ(h.startSolid, alone[i].startSolid) << i;
      ASSERT_EQ(h.touchFraction, alone[i].touchFraction) << i;
      ASSERT_EQ(h.point.x, alone[i].point.x) << i;
    }
  }
}

// The closed form the comparisons trust, against bisection on the exact distance.
TEST(BrushTrace, ClosedFormReferenceAgreesWithBisection) {
  const Level& l = LoadLevel("ctf_inyard.bsp");
  REQUIRE_LEVEL(l);
  const RefWorld ref(l.scene, false);
  int checked = 0;
  for (const Sweep& w : RandomSweeps(l.scene, 1500, 4)) {
    const V a = FromP(w.a), D = FromP(w.b) - a;
    ref.Near(a, D, w.r, [&](const RefBrush& b) {
      const RefContact c = ClosedForm(b, a, D, w.r);
      if (c.s0 <= w.r) return;
      const double t = Bisection(b, a, D, w.r);
      if (c.t == kInf) {
        EXPECT_TRUE(t == kInf || std::fabs(t - 1) * Len(D) < 1e-3);
      } else {
        EXPECT_NEAR(c.t * Len(D), t * Len(D), 1e-3);
      }
      ++checked;
    });
  }
  EXPECT_GT(checked, 1000);
}

// ---- a crafted box: faces, edges, corners, rays, zero-length sweeps, start solid ----

Scene BoxScene() {
  // The box [0, 10] x [0, 10] x [0, 10], one brush in the back leaf of one node.
  Scene s;
  BrushWorld& w = s.collision;
  const point3 normals[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int i = 0; i < 6; ++i) {
    w.planes.emplace_back(normals[i], i % 2 == 0 ? -10.0f : 0.0f);
    w.sides.push_back({static_cast<uint32_t>(i)});
  }
  w.nodes.push_back({0, {-1, -2}});
  w.leaves.push_back({0, 0});
  w.leaves.push_back({0, 1});
  w.leafBrushes.push_back(0);
  w.brushes.push_back({0, 6, kContentsSolid});
  return s;
}

TEST(BrushTrace, BoxFaceEdgeAndCorner) {
  const BrushTracer t(BoxScene());
  EXPECT_EQ(t.Stats().solidBrushes, 1u);
  EXPECT_EQ(t.Stats().edges, 12u);
  EXPECT_EQ(t.Stats().corners, 8u);
  // Face: from x = -20 towards the box, radius 2: touches at x = -2.
  SweepHit h = t.Sweep({-20, 5, 5}, {20, 5, 5}, 2);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.touchFraction * 40, 18.0, 1e-5);
  EXPECT_NEAR(h.point.x, -2.125f, 1e-4f);  // kSweepBackoff along the normal (head-on)
  EXPECT_EQ(h.normal.x, -1.0f);
  // Edge: along +y at x = 5, z = -1, radius 2: the face y = 0 is missed (its foot would be at
  // z = -1), the cylinder about the edge y = z = 0 is met at y = -sqrt(3).
  h = t.Sweep({5, -20, -1}, {5, 20, -1}, 2);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(-20 + h.touchFraction * 40, -std::sqrt(3.0), 1e-5);
  EXPECT_NEAR(h.normal.y, -std::sqrt(3.0f) / 2, 1e-5f);
  EXPECT_NEAR(h.normal.z, -0.5f, 1e-5f);
  // Corner: along the diagonal towards (0, 0, 0): touches at distance 2 from the corner.
  h = t.Sweep({-20, -20, -20}, {5, 5, 5}, 2);
  ASSERT_TRUE(h.hit);
  const double along = std::sqrt(3.0) * 20 - 2;  // from the start to the touch
  EXPECT_NEAR(h.touchFraction * std::sqrt(3.0) * 25, along, 1e-4);
  EXPECT_NEAR(h.normal.x, -1 / std::sqrt(3.0f), 1e-5f);
  // Passing the corner 1.9 from it (pushed-out planes alone would say hit): free.
  const float off = 1.9f / std::sqrt(2.0f);
  h = t.Sweep({-off, -off, -20}, {-off, -off, 20}, 2);
  EXPECT_TRUE(h.hit);  // 1.9 < 2: the edge x = y = 0 is within reach
  h = t.Sweep({-1.5f, -1.5f, -20}, {-1.5f, -1.5f, 20}, 2);
  EXPECT_FALSE(h.hit);  // 2.12 from the edge: the planes alone would have stopped it
  EXPECT_EQ(h.fraction, 1.0f);
  EXPECT_EQ(h.point.z, 20.0f);
}

TEST(BrushTrace, RaysZeroLengthAndStartSolid) {
  const BrushTracer t(BoxScene());
  SweepHit h = t.Sweep({5, 5, -10}, {5, 5, 30}, 0);  // a ray
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.touchFraction * 40, 10.0, 1e-6);
  EXPECT_EQ(h.normal.z, -1.0f);
  h = t.Sweep({5, 5, -10}, {5, 5, -10}, 3);  // zero length, free
  EXPECT_FALSE(h.hit);
  EXPECT_EQ(h.fraction, 1.0f);
  h = t.Sweep({5, 5, -2}, {5, 5, -2}, 3);  // zero length, overlapping
  EXPECT_TRUE(h.startSolid);
  EXPECT_EQ(h.normal.z, -1.0f);
  h = t.Sweep({5, 5, 5}, {5, 5, 50}, 0);  // a ray from inside
  EXPECT_TRUE(h.startSolid);
  EXPECT_EQ(h.fraction, 0.0f);
  EXPECT_EQ(h.point.z, 5.0f);
  // Touching at the start (inside the skin): moving in stops at 0, moving away or along is free.
  h = t.Sweep({5, 5, -3.001f}, {5, 5, 5}, 3);
  EXPECT_TRUE(h.hit && !h.startSolid);
  EXPECT_EQ(h.fraction, 0.0f);
  h = t.Sweep({5, 5, -3.001f}, {5, 5, -20}, 3);
  EXPECT_FALSE(h.hit);
  h = t.Sweep({5, 5, -2.999f}, {20, 5, -2.999f}, 3);
  EXPECT_FALSE(h.hit);
  // Non-finite input and radius: a free move, no NaN.
  h = t.Sweep({std::nanf(""), 0, 0}, {1, 1, 1}, 1);
  EXPECT_FALSE(h.hit);
  h = t.Sweep({-20, 5, 5}, {20, 5, 5}, std::nanf(""));
  EXPECT_TRUE(h.hit);
  EXPECT_NEAR(h.touchFraction * 40, 20.0, 1e-5);
  // Coordinates of 1e6: no NaN.
  h = t.Sweep({1e6f, 1e6f, 1e6f}, {-1e6f, -1e6f, -1e6f}, 5);
  EXPECT_TRUE(h.hit);
  EXPECT_TRUE(IsFinite(h.point) && IsFinite(h.normal));
}

TEST(BrushTrace, SceneWithoutLevelIsEmpty) {
  Scene s;
  const BrushTracer t(s);
  EXPECT_FALSE(t.Sweep({0, 0, 0}, {100, 0, 0}, 5).hit);
  EXPECT_TRUE(t.Triangles().empty());
}

TEST(BrushTrace, TrianglesCoverTheBoxOutward) {
  const BrushTracer t(BoxScene());
  const auto tris = t.Triangles();
  ASSERT_EQ(tris.size(), 12u);
  double area = 0;
  for (const auto& tri : tris) {
    const point3 n = (tri[1] - tri[0]) ^ (tri[2] - tri[0]);
    const point3 mid = (tri[0] + tri[1] + tri[2]) / 3.0f - point3(5, 5, 5);
    EXPECT_GT(n * mid, 0.0f);  // plane3(a, b, c) faces outward
    area += n.Mag() / 2;
  }
  EXPECT_NEAR(area, 600.0, 1e-3);
}

// ---- the slide move ----

TEST(SlideMove, SlidesAlongAFloorAndStopsHeadOn) {
  const BrushTracer t(BoxScene());
  // On top of the box (y = 10), falling and moving along x: lands, then slides.
  SlideStep s = SlideMove(t, {2, 14, 5}, {3, -8, 0}, 2, 1.0f);
  ASSERT_EQ(s.hits.size(), 1u);
  EXPECT_NEAR(s.end.y, 12.125f, 1e-3f);
  EXPECT_NEAR(s.end.x, 5.0f, 1e-2f);  // all of the x motion is kept
  EXPECT_NEAR(s.velocity.y, 0.0f, 1e-6f);
  EXPECT_NEAR(s.velocity.x, 3.0f, 1e-6f);
  // Head-on into a face: stops.
  s = SlideMove(t, {-10, 5, 5}, {100, 0, 0}, 2, 1.0f);
  EXPECT_NEAR(s.end.x, -2.125f, 1e-3f);
  EXPECT_NEAR(s.velocity.Mag(), 0.0f, 1e-6f);
  s = SlideMove(t, {5, 5, 5}, {100, 0, 0}, 2, 1.0f);
  EXPECT_TRUE(s.startSolid);
  EXPECT_EQ(s.end.x, 5.0f);
}

// Boxes in one leaf (a tree of no nodes).
Scene Boxes(const std::vector<std::pair<point3, point3>>& boxes) {
  Scene s;
  BrushWorld& w = s.collision;
  w.leaves.push_back({0, static_cast<uint32_t>(boxes.size())});
  for (const auto& [lo, hi] : boxes) {
    const uint32_t first = static_cast<uint32_t>(w.sides.size());
    const point3 normals[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    const float d[6] = {-hi.x, lo.x, -hi.y, lo.y, -hi.z, lo.z};
    for (int i = 0; i < 6; ++i) {
      w.sides.push_back({static_cast<uint32_t>(w.planes.size())});
      w.planes.emplace_back(normals[i], d[i]);
    }
    w.leafBrushes.push_back(static_cast<uint32_t>(w.brushes.size()));
    w.brushes.push_back({first, 6, kContentsPlayerClip});
  }
  return s;
}

TEST(SlideMove, FollowsTheCreaseOfTwoSurfacesAndStopsAtThree) {
  // A floor (y < 0) and a wall (x > 90), and a second wall (z > 90) for the third surface.
  const BrushTracer t(Boxes({{{0, -10, 0}, {100, 0, 100}}, {{90, 0, 0}, {100, 100, 100}}}));
  // Down and into the wall: it slides along their crease (z) and keeps only that motion.
  SlideStep s = SlideMove(t, {80, 5, 10}, {40, -40, 10}, 2, 1.0f);
  ASSERT_EQ(s.hits.size(), 2u);
  EXPECT_NEAR(s.end.x, 87.875f, 1e-2f);
  EXPECT_NEAR(s.end.y, 2.125f, 1e-2f);
  EXPECT_GT(s.end.z, 15.0f);
  EXPECT_NEAR(s.velocity.x, 0.0f, 1e-5f);
  EXPECT_NEAR(s.velocity.y, 0.0f, 1e-5f);
  EXPECT_NEAR(s.velocity.z, 10.0f, 1e-4f);
  const BrushTracer corner(Boxes({{{0, -10, 0}, {100, 0, 100}},
                                  {{90, 0, 0}, {100, 100, 100}},
                                  {{0, 0, 90}, {100, 100, 100}}}));
  s = SlideMove(corner, {80, 5, 80}, {40, -40, 40}, 2, 1.0f);
  EXPECT_EQ(s.hits.size(), 3u);
  EXPECT_EQ(s.velocity.MagSquared(), 0.0f);  // the inner corner of three surfaces stops it
  EXPECT_NEAR(s.end.x, 87.875f, 1e-2f);
  EXPECT_NEAR(s.end.y, 2.125f, 1e-2f);
  EXPECT_NEAR(s.end.z, 87.875f, 1e-2f);
}

void RandomSlides(CollideWorld world, int count) {
  const Level& l = LoadLevel("ctf_inyard.bsp");
  REQUIRE_LEVEL(l);
  const BrushTracer tracer(l.scene, world);
  const RefWorld ref(l.scene, world == CollideWorld::All);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int moves = 0, steps = 0, bumps = 0;
  for (int i = 0; moves < count && i < 100 * count; ++i) {
    const Camera& c = l.scene.cameras[static_cast<size_t>(i) % l.scene.cameras.size()];
    const float r = i % 5 == 0 ? 0.0f : 4.0f + 28.0f * std::fabs(u(rng));
    point3 p = c.eye + point3(u(rng), u(rng), u(rng)) * 200.0f;
    if (ref.MinDistance(FromP(p), r) < r + 0.5) continue;  // start out of solid
    // Up to 3000 units a second: 50 a step, more than any wall is thick at some angles.
    point3 v = point3(u(rng), u(rng), u(rng)) * (3000.0f * std::fabs(u(rng)));
    // One in four falls as well (onto floors, then along them), one in four along an axis, and
    // some are very fast.
    if (i % 4 == 1) v.y = -std::fabs(v.y) - 400.0f;
    if (i % 4 == 2) v = point3(v.x, 0.0f, 0.0f);
    if (i % 16 == 3) v *= 40.0f;  // up to 120,000 units a second: 2,000 a step
    ++moves;
    for (int step = 0; step < 60; ++step) {
      const SlideStep s = SlideMove(tracer, p, v, r, 1.0f / 60.0f);
      ASSERT_FALSE(s.startSolid);
      ++steps;
      bumps += static_cast<int>(s.hits.size());
      std::vector<point3> path = {p};
      path.insert(path.end(), s.hits.begin(), s.hits.end());
      path.push_back(s.end);
      for (size_t k = 0; k + 1 < path.size(); ++k) {
        // The centre's path enters no brush (a ray), nor does a slightly smaller sphere.
        const V a = FromP(path[k]), D = FromP(path[k + 1]) - a;
        ref.Near(a, D, r, [&](const RefBrush& b) {
          ASSERT_FALSE(RayEnters(b, a, D, -2 * kSweepSkin))
              << "segment crosses a brush, move " << moves << " step " << step;
          const double shrunk = r - 2 * kSweepSkin;
          if (shrunk > 0) {
            ASSERT_EQ(ClosedForm(b, a, D, shrunk).t, kInf) << "move " << moves << " step " << step;
          }
        });
        if (testing::Test::HasFatalFailure()) return;
      }
      ASSERT_GE(ref.MinDistance(FromP(s.end), r) - r, -kSweepSkin);
      p = s.end;
      v = s.velocity;
    }
  }
  std::printf("slide (%s): %d moves (sanitized build: %d), %d steps, %d bumps\n",
              world == CollideWorld::All ? "brushes and patches" : "brushes", moves,
              GIMBAL_COLLIDE_SANITIZED, steps, bumps);
  EXPECT_EQ(moves, count);
  EXPECT_GT(bumps, moves);
}

// GIMBAL_TEST_SLIDES=N runs N random slides through the brushes instead of kSlideMoves (issue
// #13 asks for a million: GIMBAL_TEST_SLIDES=1000000, 380 s of one core in release). The count
// is printed.
int SlideMovesWanted() {
  const char* env = std::getenv("GIMBAL_TEST_SLIDES");
  if (env == nullptr || *env == '\0') return kSlideMoves;
  char* end = nullptr;
  const long n = std::strtol(env, &end, 10);
  if (*end != '\0' || n <= 0 || n > 100'000'000) {
    ADD_FAILURE() << "GIMBAL_TEST_SLIDES='" << env << "' is not a count in 1..100000000";
    return kSlideMoves;
  }
  std::printf("GIMBAL_TEST_SLIDES: %ld moves\n", n);
  return static_cast<int>(n);
}

// Patch triangles have no inside: for them the smaller sphere's sweep is the check.
TEST(SlideMove, RandomMovesStayOutOfSolidAndCrossNoWall) {
  RandomSlides(CollideWorld::Brushes, SlideMovesWanted());
}
TEST(SlideMove, RandomMovesAmongPatchesCrossNoSurface) {
  RandomSlides(CollideWorld::All, kSlideMoves / 4);
}

}  // namespace
}  // namespace gimbal
