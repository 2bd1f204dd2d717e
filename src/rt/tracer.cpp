// The Whitted ray tracer (tracer.hpp): the frame's tiles on the pool, camera samples, surfaces,
// their lighting with shadow rays, and the mirrored and refracted rays.
#include "gimbal/rt/tracer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numbers>
#include <vector>

#include "gimbal/core/check.hpp"
#include "gimbal/core/thread_pool.hpp"
#include "gimbal/shade/texture_sampler.hpp"

namespace gimbal {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Cut-out texels a ray passes before it gives up and counts as a miss (a stack of foliage).
constexpr int kMaxPassThrough = 64;
constexpr int32_t kHidden = -1;  // a triangle outside every mesh range: the rasterizer skips it

// A material as the tracer uses it (FrameMaterial's counterpart).
struct TraceMaterial {
  SurfaceColors colors;
  const Texture* texture = nullptr;   // diffuse, with uv0
  const Texture* lightmap = nullptr;  // with uv1: baked light, not lit
  bool alphaTest = false;
  uint32_t emissiveBytes = 0;  // lightmapped: the emissive colour as bytes (alpha 0)
  float reflect = 0.0f;        // weight of the mirrored ray
  bool transparent = false;
  float ior = 1.5f;
};

struct TraceInstance {
  const Mesh* mesh = nullptr;
  matrix4 world, toView;
  normalMatrix viewNormals;
  bool hasNormals = false, hasUv0 = false, hasUv1 = false, hasColors = false;
  uint32_t firstTriangle = 0;                   // its triangles' first index among all instances'
  const std::vector<int32_t>* slots = nullptr;  // per triangle of the mesh: material or kHidden
};

// The footprint of one pixel where a ray meets a surface: a camera ray's differentials (the
// origin's and the unit direction's change per pixel in x and y), or for the others the width of
// the pixel's cone there.
struct Footprint {
  bool differentials = false;
  point3 dOdx, dDdx, dOdy, dDdy;
  float coneWidth = 0.0f;
};

// A ray on its way: unit direction; the pixel's spread angle and the path's length before it,
// for the cone footprint.
struct PathRay {
  ray3 r;
  Footprint footprint;  // the camera ray's differentials (coneWidth unused)
  float spread = 0.0f;
  float pathLength = 0.0f;
};

// Where a ray meets a visible surface.
struct Surface {
  hit3 hit;
  const TraceInstance* inst = nullptr;
  const TraceMaterial* material = nullptr;
  uint32_t idx[3] = {0, 0, 0};
  point3 a, b, c;                         // world-space vertices
  point3 p;                               // world-space point, from the barycentrics
  point3 ng;                              // unit geometric normal, on the side the ray came from
  point3 dir;                             // the ray's unit direction
  bool front = false;                     // the ray met the front face
  float w0 = 1.0f, w1 = 0.0f, w2 = 0.0f;  // barycentrics of a, b, c
  float coneWidth = 0.0f;                 // the pixel's footprint width here (non-camera rays)
  Footprint footprint;                    // with its differentials for camera rays
};

bool Finite(const point3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}
float MaxAbs(const point3& p) { return std::max({std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)}); }
float Finite0(float v) { return std::isfinite(v) ? v : 0.0f; }

// How far a ray leaving a surface starts off it: a few thousand float steps at the point's
// magnitude, so that it does not meet the surface it leaves.
float Offset(const point3& p) {
  const float m = MaxAbs(p);
  return 2e-5f * (1.0f + (std::isfinite(m) ? m : 0.0f));
}

// A counter-based random stream (splitmix64), seeded by a pixel and a purpose.
struct Random {
  uint64_t state;
  Random(int x, int y, uint64_t stream)
      : state((uint64_t(uint32_t(x)) << 32 | uint32_t(y)) * 0xD1B54A32D192ED03ull + stream) {}
  float Next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return float(z >> 40) * (1.0f / 16777216.0f);  // [0, 1)
  }
};

// The tent's inverse distribution on [-1, 1] for u in [0, 1).
float TentOffset(float u) {
  return u < 0.5f ? -1.0f + std::sqrt(2.0f * u) : 1.0f - std::sqrt(2.0f - 2.0f * u);
}

// The strata of N samples: rows x cols with rows the largest divisor of N not above sqrt(N).
int StrataRows(int n) {
  int rows = 1;
  for (int r = 1; r * r <= n; ++r)
    if (n % r == 0) rows = r;
  return rows;
}

// Two unit vectors completing n (unit) to an orthonormal basis.
void Basis(const point3& n, point3& s, point3& t) {
  const point3 helper = std::fabs(n.x) < 0.6f ? point3(1, 0, 0) : point3(0, 1, 0);
  s = (helper ^ n).Normalized();
  t = n ^ s;
}

uv2 Mix(const uv2& a, const uv2& b, const uv2& c, float w0, float w1, float w2) {
  return {a.u * w0 + b.u * w1 + c.u * w2, a.v * w0 + b.v * w1 + c.v * w2};
}

}  // namespace

struct Tracer::Impl {
  explicit Impl(int threads) : pool(threads) {}

  struct Scratch {
    LightRig rig;  // the frame's rig with the blocked lights' diffuse and specular cleared
  };

  ThreadPool pool;
  std::vector<Scratch> scratch;

  // The frame.
  const TraceOptions* o = nullptr;
  const Accel* accel = nullptr;
  View view;
  matrix4 toWorld;                       // the view matrix's inverse
  std::vector<TraceMaterial> materials;  // the scene's, then the default
  std::vector<std::vector<int32_t>> meshSlots;
  std::vector<TraceInstance> instances;  // by scene instance (mesh null where it has none)
  LightRig rig;
  std::vector<Light> worldLights;
  bool anyCutOut = false;
  // Camera ray differentials of the unnormalised direction (it is affine in x and y).
  point3 dirDx, dirDy, originDx, originDy;

  void Prepare(const Scene& scene, const View& v, std::span<const Light> lights,
               const color4& ambient);

  // The first visible surface along `ray` (past cut-outs), counting the rays into `kind`.
  bool FindSurface(const PathRay& ray, size_t& kind, TraceRayCounts& n, Surface& s) const;
  // Whether anything opaque lies on `r` (a shadow or occlusion ray, counted into `kind`).
  bool Occluded(const ray3& r, size_t& kind, TraceRayCounts& n) const;
  // The filtered texel of `tex` at uv with the footprint of `s`.
  uint32_t SampleAt(const Texture& tex, const Surface& s, int set, const uv2& uv) const;
  // Fills the surface record of hit h on ray r; false when the triangle is not drawn.
  bool MakeSurface(const PathRay& ray, const hit3& h, Surface& s) const;
  // The colour a mirrored ray brings back (counted as a reflection ray).
  color4 Trace(const PathRay& ray, int depth, Scratch& sc, TraceRayCounts& n) const;
  color4 Shade(const PathRay& ray, const Surface& s, int depth, Scratch& sc,
               TraceRayCounts& n) const;
  point3 ViewNormal(const Surface& s) const;
  PathRay CameraPathRay(float x, float y) const;
  float AmbientOcclusion(const Surface& s, int x, int y, TraceRayCounts& n) const;
};

void Tracer::Impl::Prepare(const Scene& scene, const View& v, std::span<const Light> lights,
                           const color4& ambient) {
  view = v;
  toWorld = matrix4::Inverse(v.view);
  rig.Set(lights, ambient, v.view, o->lighting);
  worldLights.assign(lights.begin(), lights.end());

  const size_t slots = scene.materials.size() + 1;
  materials.resize(slots);
  anyCutOut = false;
  for (size_t i = 0; i < slots; ++i) {
    static const Material kDefault;
    const Material& m = i < scene.materials.size() ? scene.materials[i] : kDefault;
    TraceMaterial& t = materials[i];
    t.colors = {m.ambient, m.diffuse, m.specular, m.emissive, m.power};
    auto texture = [&](int index) -> const Texture* {
      if (!o->textures || index < 0 || size_t(index) >= scene.textures.size()) return nullptr;
      const Texture& tex = scene.textures[size_t(index)];
      return tex.levels.empty() || tex.Width() <= 0 || tex.Height() <= 0 ? nullptr : &tex;
    };
    t.texture = texture(m.diffuseTexture);
    t.lightmap = texture(m.lightmap);
    t.alphaTest = m.alphaTest && t.texture != nullptr;
    t.emissiveBytes = Image::PackRgba8(color4(m.emissive.r, m.emissive.g, m.emissive.b, 0.0f));
    t.reflect = m.reflectivity > 0.0f ? std::min(m.reflectivity, 1.0f) : (m.mirror ? 1.0f : 0.0f);
    t.transparent = m.transparent;
    t.ior = std::isfinite(m.ior) && m.ior > 0.0f ? m.ior : 1.0f;
  }

  // Which material each triangle of each mesh has (the last range naming it), as the
  // rasterizer's chunks assign them.
  meshSlots.resize(scene.meshes.size());
  for (size_t mi = 0; mi < scene.meshes.size(); ++mi) {
    const Mesh& mesh = scene.meshes[mi];
    std::vector<int32_t>& table = meshSlots[mi];
    const size_t triangles = mesh.indices.size() / 3;
    auto slotOf = [&](int material) {
      return int32_t(material >= 0 && size_t(material) < scene.materials.size() ? material
                                                                                : slots - 1);
    };
    if (mesh.ranges.empty()) {
      table.assign(triangles, slotOf(-1));
    } else {
      table.assign(triangles, kHidden);
      for (const MeshRange& r : mesh.ranges) {
        const size_t first = r.firstIndex / 3;
        if (first >= triangles) continue;
        const size_t end = first + std::min<size_t>(r.indexCount / 3, triangles - first);
        std::fill(table.begin() + ptrdiff_t(first), table.begin() + ptrdiff_t(end),
                  slotOf(r.material));
      }
    }
  }

  instances.assign(scene.instances.size(), TraceInstance{});
  uint32_t first = 0;
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& in = scene.instances[i];
    TraceInstance& t = instances[i];
    t.firstTriangle = first;
    if (in.mesh < 0 || size_t(in.mesh) >= scene.meshes.size()) continue;
    const Mesh& mesh = scene.meshes[size_t(in.mesh)];
    t.mesh = &mesh;
    t.world = in.world;
    t.toView = in.world * v.view;
    t.viewNormals = matrix4::NormalMatrix(t.toView);
    const size_t n = mesh.positions.size();
    t.hasNormals = mesh.normals.size() == n;
    t.hasUv0 = mesh.uv0.size() == n;
    t.hasUv1 = mesh.uv1.size() == n;
    t.hasColors = mesh.colors.size() == n;
    t.slots = &meshSlots[size_t(in.mesh)];
    first += uint32_t(mesh.TriangleCount());
    for (const int32_t slot : *t.slots)
      if (slot != kHidden && materials[size_t(slot)].alphaTest) {
        anyCutOut = true;
        break;
      }
  }

  const int w = o->width, h = o->height;
  const ray3 r00 = CameraRay(v, w, h, 0.0f, 0.0f);
  const ray3 r10 = CameraRay(v, w, h, 1.0f, 0.0f);
  const ray3 r01 = CameraRay(v, w, h, 0.0f, 1.0f);
  dirDx = r10.dir - r00.dir;
  dirDy = r01.dir - r00.dir;
  originDx = r10.origin - r00.origin;
  originDy = r01.origin - r00.origin;
}

PathRay Tracer::Impl::CameraPathRay(float x, float y) const {
  const ray3 c = CameraRay(view, o->width, o->height, x, y);
  PathRay p;
  const float len = c.dir.Mag();
  const point3 d = len > 0.0f ? c.dir / len : point3();
  p.r = ray3(c.origin, d, o->tMin, o->tMax);
  // The unit direction's derivative: (D' - d (d . D')) / |D|.
  Footprint& f = p.footprint;
  f.differentials = len > 0.0f;
  if (f.differentials) {
    f.dDdx = (dirDx - d * (d * dirDx)) / len;
    f.dDdy = (dirDy - d * (d * dirDy)) / len;
    f.dOdx = originDx;
    f.dOdy = originDy;
  }
  p.spread = std::max(f.dDdx.Mag(), f.dDdy.Mag());
  return p;
}

bool Tracer::Impl::MakeSurface(const PathRay& ray, const hit3& h, Surface& s) const {
  if (h.instance >= instances.size()) return false;
  const TraceInstance& inst = instances[h.instance];
  if (inst.mesh == nullptr || h.primitive >= inst.slots->size()) return false;
  const int32_t slot = (*inst.slots)[h.primitive];
  if (slot == kHidden) return false;
  const Mesh& mesh = *inst.mesh;
  s.hit = h;
  s.inst = &inst;
  s.material = &materials[size_t(slot)];
  for (int k = 0; k < 3; ++k) {
    s.idx[k] = mesh.indices[size_t(h.primitive) * 3 + size_t(k)];
    if (s.idx[k] >= mesh.positions.size()) return false;  // never hit: the soup has no area there
  }
  s.a = mesh.positions[s.idx[0]] * inst.world;
  s.b = mesh.positions[s.idx[1]] * inst.world;
  s.c = mesh.positions[s.idx[2]] * inst.world;
  s.w1 = h.u;
  s.w2 = h.v;
  s.w0 = 1.0f - h.u - h.v;
  s.p = s.a * s.w0 + s.b * s.w1 + s.c * s.w2;
  if (!Finite(s.p)) s.p = ray.r.At(h.t);
  s.front = h.normal * ray.r.dir < 0.0f;
  s.ng = h.normal.Normalized();
  if (!s.front) s.ng = -s.ng;
  s.dir = ray.r.dir;
  s.footprint = ray.footprint;
  s.coneWidth = ray.spread * (ray.pathLength + h.t);
  return true;
}

bool Tracer::Impl::FindSurface(const PathRay& ray, size_t& kind, TraceRayCounts& n,
                               Surface& s) const {
  PathRay q = ray;
  for (int pass = 0; pass <= kMaxPassThrough; ++pass) {
    ++(pass == 0 ? kind : n.passThrough);
    const std::optional<hit3> h = accel->Intersect(q.r);
    if (!h) return false;
    const bool drawn = MakeSurface(q, *h, s);
    if (drawn && !s.material->alphaTest) return true;
    if (drawn) {
      const TraceInstance& inst = *s.inst;
      const Mesh& mesh = *inst.mesh;
      const uv2 uv = inst.hasUv0 ? Mix(mesh.uv0[s.idx[0]], mesh.uv0[s.idx[1]], mesh.uv0[s.idx[2]],
                                       s.w0, s.w1, s.w2)
                                 : uv2{};
      if (Image::UnpackRgba8(SampleAt(*s.material->texture, s, 0, uv)).a >= 0.5f) return true;
    }
    // Passes on: the same ray, from just past this hit.
    q.r.tMin = std::nextafter(h->t, kInf);
    if (!(q.r.tMin <= q.r.tMax)) return false;
  }
  return false;
}

bool Tracer::Impl::Occluded(const ray3& r, size_t& kind, TraceRayCounts& n) const {
  if (!anyCutOut) {
    ++kind;
    return accel->IntersectP(r);
  }
  PathRay p;
  p.r = r;
  Surface s;
  return FindSurface(p, kind, n, s);
}

uint32_t Tracer::Impl::SampleAt(const Texture& tex, const Surface& s, int set,
                                const uv2& uv) const {
  const TraceInstance& inst = *s.inst;
  const Mesh& mesh = *inst.mesh;
  const bool has = set == 0 ? inst.hasUv0 : inst.hasUv1;
  const std::vector<uv2>& uvs = set == 0 ? mesh.uv0 : mesh.uv1;
  const uv2 ta = has ? uvs[s.idx[0]] : uv2{}, tb = has ? uvs[s.idx[1]] : uv2{},
            tc = has ? uvs[s.idx[2]] : uv2{};
  const double w = tex.levels[0].width, h = tex.levels[0].height;
  const double e1u = double(tb.u) - ta.u, e1v = double(tb.v) - ta.v;
  const double e2u = double(tc.u) - ta.u, e2v = double(tc.v) - ta.v;
  float dudx = 0.0f, dvdx = 0.0f, dudy = 0.0f, dvdy = 0.0f;
  const double ax = double(s.b.x) - s.a.x, ay = double(s.b.y) - s.a.y, az = double(s.b.z) - s.a.z;
  const double bx = double(s.c.x) - s.a.x, by = double(s.c.y) - s.a.y, bz = double(s.c.z) - s.a.z;
  if (s.footprint.differentials) {
    // Where the neighbouring pixels' rays meet the triangle's plane: dP = dO + t dD + dt D with
    // dt = -(n . (dO + t dD)) / (n . D); then dP in the triangle's barycentrics (least squares
    // on its two edges), and so in texture space.
    const double e11 = ax * ax + ay * ay + az * az, e22 = bx * bx + by * by + bz * bz;
    const double e12 = ax * bx + ay * by + az * bz;
    const double det = e11 * e22 - e12 * e12;
    const point3& n = s.ng;
    auto derivative = [&](const point3& dO, const point3& dD, const point3& dir, float t, float& du,
                          float& dv) {
      const point3 q = dO + dD * t;
      const double nd = double(n.x) * dir.x + double(n.y) * dir.y + double(n.z) * dir.z;
      const double dt =
          nd != 0.0 ? -(double(n.x) * q.x + double(n.y) * q.y + double(n.z) * q.z) / nd : 0.0;
      const double px = q.x + dt * dir.x, py = q.y + dt * dir.y, pz = q.z + dt * dir.z;
      const double r1 = ax * px + ay * py + az * pz, r2 = bx * px + by * py + bz * pz;
      const double beta = det != 0.0 ? (e22 * r1 - e12 * r2) / det : 0.0;
      const double gamma = det != 0.0 ? (e11 * r2 - e12 * r1) / det : 0.0;
      du = float(beta * e1u + gamma * e2u);
      dv = float(beta * e1v + gamma * e2v);
    };
    derivative(s.footprint.dOdx, s.footprint.dDdx, s.dir, s.hit.t, dudx, dvdx);
    derivative(s.footprint.dOdy, s.footprint.dDdy, s.dir, s.hit.t, dudy, dvdy);
  } else {
    // The cone: its width on the surface (stretched by the slant) times the texels per unit
    // length of this triangle's mapping.
    const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
    const double worldArea = std::sqrt(cx * cx + cy * cy + cz * cz);
    const double texelArea = std::fabs(e1u * e2v - e1v * e2u) * w * h;
    if (worldArea > 0.0) {
      const double slant = std::max(std::fabs(double(s.ng * s.dir)), 0.05);
      const double rho = double(s.coneWidth) / slant * std::sqrt(texelArea / worldArea);
      dudx = float(rho / w);
    }
  }
  return SampleTexel(tex, uv.u, uv.v, dudx, dvdx, dudy, dvdy);
}

point3 Tracer::Impl::ViewNormal(const Surface& s) const {
  const TraceInstance& inst = *s.inst;
  point3 n;
  if (inst.hasNormals) {
    // As the rasterizer: each vertex normal to view space and renormalised, then interpolated.
    const std::vector<point3>& ns = inst.mesh->normals;
    n = TransformNormal(ns[s.idx[0]], inst.viewNormals) * s.w0 +
        TransformNormal(ns[s.idx[1]], inst.viewNormals) * s.w1 +
        TransformNormal(ns[s.idx[2]], inst.viewNormals) * s.w2;
    n = n.Normalized();
  }
  // No normals, or ones that cancel: the face's.
  if (n.MagSquared() == 0.0f) return TransformVector(s.ng, view.view).Normalized();
  return s.front ? n : -n;
}

color4 Tracer::Impl::Trace(const PathRay& ray, int depth, Scratch& sc, TraceRayCounts& n) const {
  Surface s;
  if (!FindSurface(ray, n.reflection, n, s)) return o->background;
  return Shade(ray, s, depth, sc, n);
}

color4 Tracer::Impl::Shade(const PathRay& ray, const Surface& s, int depth, Scratch& sc,
                           TraceRayCounts& n) const {
  const TraceMaterial& m = *s.material;
  const TraceInstance& inst = *s.inst;
  const Mesh& mesh = *inst.mesh;
  const uv2 uv0 = inst.hasUv0 ? Mix(mesh.uv0[s.idx[0]], mesh.uv0[s.idx[1]], mesh.uv0[s.idx[2]],
                                    s.w0, s.w1, s.w2)
                              : uv2{};
  color4 local;
  color3 specular;
  point3 nView;
  bool haveNormal = false;
  if (m.lightmap != nullptr) {
    // Baked light, in bytes (ModulateTexels), as the rasterizer forms it.
    const uv2 uv1 = inst.hasUv1 ? Mix(mesh.uv1[s.idx[0]], mesh.uv1[s.idx[1]], mesh.uv1[s.idx[2]],
                                      s.w0, s.w1, s.w2)
                                : uv2{};
    const uint32_t c = m.texture != nullptr ? SampleAt(*m.texture, s, 0, uv0) : 0xFFFFFFFFu;
    local =
        Image::UnpackRgba8(ModulateTexels(c, SampleAt(*m.lightmap, s, 1, uv1), m.emissiveBytes));
  } else {
    SurfaceColors colors = m.colors;
    if (inst.hasColors) {
      const std::vector<color4>& cs = mesh.colors;
      colors.diffuse = cs[s.idx[0]] * s.w0 + cs[s.idx[1]] * s.w1 + cs[s.idx[2]] * s.w2;
    }
    const std::vector<point3>& ps = mesh.positions;
    const point3 pView = TransformPoint(ps[s.idx[0]], inst.toView) * s.w0 +
                         TransformPoint(ps[s.idx[1]], inst.toView) * s.w1 +
                         TransformPoint(ps[s.idx[2]], inst.toView) * s.w2;
    nView = ViewNormal(s);
    haveNormal = true;
    const LightRig* lit = &rig;
    if (o->shadows && !rig.lights.empty()) {
      // The rig with the blocked lights' diffuse and specular cleared. Only lights that would
      // add diffuse light (the tests of LightPoint) get a shadow ray.
      sc.rig.lights = rig.lights;
      sc.rig.globalAmbient = rig.globalAmbient;
      sc.rig.options = rig.options;
      const point3 origin = s.p + s.ng * Offset(s.p);
      for (size_t i = 0; i < rig.lights.size(); ++i) {
        const PreparedLight& l = rig.lights[i];
        point3 toLight = l.toLight;
        if (l.type != LightType::Directional) {
          const point3 delta = l.position - pView;
          const float d2 = delta.MagSquared();
          if (d2 > l.rangeSquared || !(d2 > 0.0f)) continue;
          toLight = delta / std::sqrt(d2);
          if (l.type == LightType::Spot && -(l.axis * toLight) <= l.cosHalfPhi) continue;
        }
        if (!(nView * toLight > 0.0f)) continue;
        const Light& wl = worldLights[i];
        ray3 shadow;
        if (wl.type == LightType::Directional) {
          shadow = ray3(origin, (-wl.direction).Normalized(), 0.0f, kInf);
        } else {
          shadow = ray3(origin, wl.position - origin, 0.0f, 1.0f - 1e-4f);
        }
        if (Occluded(shadow, n.shadow, n)) {
          sc.rig.lights[i].diffuse = color3();
          sc.rig.lights[i].specular = color3();
        }
      }
      lit = &sc.rig;
    }
    const LitColor l = LightPoint(*lit, colors, pView, nView);
    specular = l.specular;
    local = Combine(l, m.texture != nullptr ? Image::UnpackRgba8(SampleAt(*m.texture, s, 0, uv0))
                                            : color4::White);
  }
  if (depth >= o->maxDepth || (m.reflect <= 0.0f && !m.transparent)) return local;

  // The shading normal in world space, facing the ray; the geometric one where it does not.
  point3 nw = haveNormal ? TransformVector(nView, toWorld).Normalized() : s.ng;
  const point3 d = ray.r.dir;
  if (!(nw * d < 0.0f)) nw = s.ng;
  const float offset = Offset(s.p);
  auto next = [&](const point3& dir, bool through) {
    PathRay r;
    r.r = ray3(s.p + s.ng * (through ? -offset : offset), dir, 0.0f, kInf);
    r.spread = ray.spread;
    r.pathLength = ray.pathLength + s.hit.t;
    return r;
  };
  auto mirrored = [&] {
    point3 dir = d - nw * (2.0f * (d * nw));
    if (!(dir * s.ng > 0.0f)) dir = d - s.ng * (2.0f * (d * s.ng));  // it must leave this side
    return next(dir.Normalized(), false);
  };
  if (!m.transparent) {
    const color4 r = Trace(mirrored(), depth + 1, sc, n);
    const float k = m.reflect;
    return {(1.0f - k) * local.r + k * r.r, (1.0f - k) * local.g + k * r.g,
            (1.0f - k) * local.b + k * r.b, local.a};
  }
  // Glass: entering through the front face, leaving through the back (vacuum outside).
  const float n1 = s.front ? 1.0f : m.ior, n2 = s.front ? m.ior : 1.0f;
  const float eta = n1 / n2;
  auto refract = [&](const point3& nn, point3& out, float& cosI, float& cosT) {
    cosI = std::min(-(d * nn), 1.0f);
    const float k = 1.0f - eta * eta * (1.0f - cosI * cosI);
    if (k < 0.0f) return false;
    cosT = std::sqrt(k);
    out = d * eta + nn * (eta * cosI - cosT);
    return true;
  };
  point3 tdir;
  float cosI = 1.0f, cosT = 1.0f;
  bool through = refract(nw, tdir, cosI, cosT);
  if (through && !(tdir * s.ng < 0.0f)) through = refract(s.ng, tdir, cosI, cosT);
  float fresnel = 1.0f;  // total internal reflection
  if (through) {
    const float rs = (n1 * cosI - n2 * cosT) / (n1 * cosI + n2 * cosT);
    const float rp = (n2 * cosI - n1 * cosT) / (n2 * cosI + n1 * cosT);
    fresnel = Finite0(0.5f * (rs * rs + rp * rp));
  }
  const color4 r = Trace(mirrored(), depth + 1, sc, n);
  color4 t = color4::Black;
  if (through) {
    Surface behind;
    const PathRay tr = next(tdir.Normalized(), true);
    t = FindSurface(tr, n.refraction, n, behind) ? Shade(tr, behind, depth + 1, sc, n)
                                                 : o->background;
  }
  const float k = 1.0f - fresnel;
  return color4(fresnel * r.r + k * t.r + specular.r, fresnel * r.g + k * t.g + specular.g,
                fresnel * r.b + k * t.b + specular.b, 1.0f)
      .Saturated();
}

float Tracer::Impl::AmbientOcclusion(const Surface& s, int x, int y, TraceRayCounts& n) const {
  point3 nw = TransformVector(ViewNormal(s), toWorld).Normalized();
  if (!(nw * s.dir < 0.0f)) nw = s.ng;
  point3 bs, bt;
  Basis(nw, bs, bt);
  const point3 origin = s.p + s.ng * Offset(s.p);
  const int count = o->aoSamples, rows = StrataRows(count), cols = count / rows;
  Random rng(x, y, 2);
  int open = 0;
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      // Cosine-weighted: a uniform point of the unit disc lifted onto the hemisphere.
      const float u1 = (float(i) + rng.Next()) / float(rows);
      const float u2 = (float(j) + rng.Next()) / float(cols);
      const float r = std::sqrt(u1), phi = 2.0f * std::numbers::pi_v<float> * u2;
      point3 dir = bs * (r * std::cos(phi)) + bt * (r * std::sin(phi)) +
                   nw * std::sqrt(std::max(0.0f, 1.0f - u1));
      if (!(dir * s.ng > 0.0f)) dir = dir - s.ng * (2.0f * (dir * s.ng));
      if (!Occluded(ray3(origin, dir, 0.0f, o->aoRadius), n.ao, n)) ++open;
    }
  }
  return float(open) / float(count);
}

Tracer::Tracer(const TraceOptions& options) : options_(options) {
  const TraceOptions& o = options_;
  GIMBAL_CHECK(o.width >= 1 && o.height >= 1 && o.width <= 16384 && o.height <= 16384);
  if (o.crop) {
    const PixelRect& c = *o.crop;
    GIMBAL_CHECK(c.x0 >= 0 && c.y0 >= 0 && c.x0 < c.x1 && c.y0 < c.y1 && c.x1 <= o.width &&
                 c.y1 <= o.height);
  }
  GIMBAL_CHECK(o.samples >= 1 && o.aoSamples >= 1 && o.tileSize >= 1 && o.maxDepth >= 0);
  GIMBAL_CHECK(o.aoRadius > 0.0f);
  impl_ = std::make_unique<Impl>(o.threads > 0 ? o.threads : AvailableCores());
}

Tracer::~Tracer() = default;

int Tracer::ThreadCount() const { return impl_->pool.Size(); }

TraceStats Tracer::Render(const Scene& scene, const Accel& accel, const View& view,
                          TraceImages& out, const TraceControl* control) {
  return Render(scene, accel, view, scene.lights, scene.ambient, out, control);
}

TraceStats Tracer::Render(const Scene& scene, const Accel& accel, const View& view,
                          std::span<const Light> lights, const color4& ambient, TraceImages& out,
                          const TraceControl* control) {
  const auto start = std::chrono::steady_clock::now();
  Impl& im = *impl_;
  const TraceOptions& o = options_;
  im.o = &o;
  im.accel = &accel;
  im.Prepare(scene, view, lights, ambient);
  im.scratch.resize(size_t(im.pool.Size()));

  const PixelRect rect = o.crop.value_or(PixelRect{0, 0, o.width, o.height});
  const int w = rect.Width(), h = rect.Height();
  out = TraceImages{};
  if (o.aovs & kAovColor) out.color = Image(w, h, 0u);
  if (o.aovs & kAovDepth) out.depth = ImageF(w, h, 1);
  if (o.aovs & kAovNormal) out.normal = ImageF(w, h, 3);
  if (o.aovs & kAovTriangle) out.triangle = ImageF(w, h, 1);
  if (o.aovs & kAovAo) out.ao = ImageF(w, h, 1);
  const bool wantColor = (o.aovs & kAovColor) != 0;
  const bool wantCentre = (o.aovs & ~uint32_t(kAovColor)) != 0;

  const int ts = o.tileSize;
  const int tilesX = (w + ts - 1) / ts, tilesY = (h + ts - 1) / ts;
  const int tiles = tilesX * tilesY;
  std::vector<TraceRayCounts> counts(static_cast<size_t>(tiles));
  std::vector<uint8_t> done(size_t(tiles), 0);
  std::atomic<int> finished{0};
  std::mutex progressMutex;
  const std::atomic<bool>* cancel = control != nullptr ? control->cancel : nullptr;
  auto cancelled = [&] { return cancel != nullptr && cancel->load(std::memory_order_relaxed); };
  const int rows = StrataRows(o.samples), cols = o.samples / rows;

  im.pool.Run(tiles, [&](int tile, int worker) {
    if (cancelled()) return;
    Impl::Scratch& sc = im.scratch[size_t(worker)];
    TraceRayCounts n;
    const int tx0 = (tile % tilesX) * ts, ty0 = (tile / tilesX) * ts;
    const int tx1 = std::min(tx0 + ts, w), ty1 = std::min(ty0 + ts, h);
    bool abandoned = false;
    for (int ly = ty0; ly < ty1 && !abandoned; ++ly) {
      if (cancelled()) {
        abandoned = true;
        break;
      }
      for (int lx = tx0; lx < tx1; ++lx) {
        const int x = rect.x0 + lx, y = rect.y0 + ly;  // in the full frame
        Surface centre;
        bool centreHit = false, centreTraced = false;
        if (wantColor) {
          color4 sum(0.0f, 0.0f, 0.0f, 0.0f);
          Random rng(x, y, 1);
          for (int i = 0; i < rows; ++i) {
            for (int j = 0; j < cols; ++j) {
              float sx = 0.5f, sy = 0.5f;
              if (o.samples > 1) {
                const float u1 = (float(j) + rng.Next()) / float(cols);
                const float u2 = (float(i) + rng.Next()) / float(rows);
                if (o.filter == PixelFilter::Tent) {
                  sx = 0.5f + TentOffset(u1);
                  sy = 0.5f + TentOffset(u2);
                } else {
                  sx = u1;
                  sy = u2;
                }
              }
              const PathRay ray = im.CameraPathRay(float(x) + sx, float(y) + sy);
              Surface s;
              color4 c = o.background;
              const bool hit = im.FindSurface(ray, n.primary, n, s);
              if (hit) {
                ++n.hits;
                c = im.Shade(ray, s, 0, sc, n);
              }
              if (o.samples == 1) {  // the pixel's centre
                centre = s;
                centreHit = hit;
                centreTraced = true;
              }
              sum += color4(Finite0(c.r), Finite0(c.g), Finite0(c.b), Finite0(c.a));
            }
          }
          out.color.At(lx, ly) = Image::PackRgba8(sum * (1.0f / float(o.samples)));
        }
        if (!wantCentre) continue;
        if (!centreTraced) {
          const PathRay ray = im.CameraPathRay(float(x) + 0.5f, float(y) + 0.5f);
          centreHit = im.FindSurface(ray, n.primary, n, centre);
          if (centreHit) ++n.hits;
        }
        if (o.aovs & kAovDepth) out.depth.At(lx, ly) = centreHit ? Finite0(centre.hit.t) : 0.0f;
        if (o.aovs & kAovNormal) {
          point3 nw;
          if (centreHit) nw = TransformVector(im.ViewNormal(centre), im.toWorld).Normalized();
          for (int k = 0; k < 3; ++k) out.normal.At(lx, ly, k) = Finite0((&nw.x)[k]);
        }
        if (o.aovs & kAovTriangle)
          out.triangle.At(lx, ly) =
              centreHit ? float(centre.inst->firstTriangle + centre.hit.primitive) : -1.0f;
        if (o.aovs & kAovAo)
          out.ao.At(lx, ly) = centreHit ? Finite0(im.AmbientOcclusion(centre, x, y, n)) : 0.0f;
      }
    }
    if (abandoned) {
      // Back to the state of a tile never started.
      for (int ly = ty0; ly < ty1; ++ly) {
        for (int lx = tx0; lx < tx1; ++lx) {
          if (wantColor) out.color.At(lx, ly) = 0u;
          if (o.aovs & kAovDepth) out.depth.At(lx, ly) = 0.0f;
          if (o.aovs & kAovNormal)
            for (int k = 0; k < 3; ++k) out.normal.At(lx, ly, k) = 0.0f;
          if (o.aovs & kAovTriangle) out.triangle.At(lx, ly) = 0.0f;
          if (o.aovs & kAovAo) out.ao.At(lx, ly) = 0.0f;
        }
      }
      return;
    }
    counts[size_t(tile)] = n;
    done[size_t(tile)] = 1;
    const int k = finished.fetch_add(1) + 1;
    if (control != nullptr && control->progress) {
      std::lock_guard<std::mutex> lock(progressMutex);
      control->progress(k, tiles);
    }
  });

  TraceStats stats;
  stats.tiles = tiles;
  for (int t = 0; t < tiles; ++t) {
    if (!done[size_t(t)]) continue;
    ++stats.tilesDone;
    const TraceRayCounts& c = counts[size_t(t)];
    stats.rays.primary += c.primary;
    stats.rays.hits += c.hits;
    stats.rays.shadow += c.shadow;
    stats.rays.reflection += c.reflection;
    stats.rays.refraction += c.refraction;
    stats.rays.ao += c.ao;
    stats.rays.passThrough += c.passThrough;
  }
  stats.ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

}  // namespace gimbal
