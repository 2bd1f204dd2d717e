// bench/trace: gimbal's ray queries against Embree 3 on the same rays, and the text's
// experiment.
//
// Scenes: the bunny (framed as `gimbal render` frames a mesh) and three Quake III levels from
// their first spawn point (ctf_inyard, oa_dm1, oa_spirit3). Ray kinds, all built once from the
// scene's camera at 1920x1080 (smoke: 192x108):
//   primary  every pixel's camera ray (shade/view.hpp's CameraRay), in 4x4 pixel blocks, the
//            order a tracer with packets would take them; closest hit;
//   shadow   from each primary hit to a point light near the eye, as segments; any hit;
//   diffuse  from each primary hit, a cosine-distributed direction about the side of the
//            surface the ray came from; closest hit.
// gimbal traces each kind through its span query (Accel::Intersect / IntersectP over chunks of
// 4,096 rays), Embree through rtcIntersect1 / rtcOccluded1 over the same chunks, on one thread
// and on all of them (the same ThreadPool hands out the chunks on both sides). Coherent primary
// rays also go through Embree's rtcIntersect8 and rtcIntersect16 packets (4x2 and 4x4 pixels).
// Embree builds its scene at RTC_BUILD_QUALITY_HIGH for tracing; the builds are timed at HIGH
// and MEDIUM against gimbal's, each on all threads.
//
// Validation: for every ray of every kind, both must agree on hit or miss and on t (to 1e-4 of
// it), up to 1 ray in 10,000 (grazing rays may round either way in two different triangle
// tests). Rays that Embree's default, non-robust triangle test lets through the shared edge of
// two triangles, where gimbal's watertight test hits one of them, are counted apart.
//
// The text's experiment: 2,048 rays of a 640x480 frame of a teapot, a torus and a floor (14,738
// triangles) through brute force, gimbal's default back end and the polygon BSP tree (the text
// reports 120x for its BSP tree).
//
// GIMBAL_BENCH_ACCEL=bvh|kdtree|bsp|... picks gimbal's back end (default: auto).
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench_util.hpp"
#include "gimbal/core/thread_pool.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/rt/accel.hpp"
#include "gimbal/shade/view.hpp"

namespace {

using namespace gimbal;

const std::string kData = GIMBAL_DATA_DIR;
const std::string kMaps = kData + "/usr/share/games/openarena/baseoa/pak1-maps.pk3";
constexpr size_t kChunk = 4096;
constexpr float kPi = 3.14159265f;

AccelKind Kind() {
  if (const char* env = std::getenv("GIMBAL_BENCH_ACCEL"))
    if (const auto k = ParseAccelKind(env)) return *k;
  return AccelKind::Auto;
}

RTCDevice Device() {
  static RTCDevice d = rtcNewDevice(nullptr);
  return d;
}

RTCScene BuildEmbree(const std::vector<triangle3>& tris, RTCBuildQuality quality) {
  RTCScene scene = rtcNewScene(Device());
  rtcSetSceneBuildQuality(scene, quality);
  RTCGeometry g = rtcNewGeometry(Device(), RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(g, quality);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        tris.size() * 3 + 1));  // + padding
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), tris.size()));
  for (size_t i = 0; i < tris.size(); ++i) {
    const point3 p[3] = {tris[i].a, tris[i].b, tris[i].c};
    for (int k = 0; k < 3; ++k) {
      v[9 * i + 3 * size_t(k)] = p[k].x;
      v[9 * i + 3 * size_t(k) + 1] = p[k].y;
      v[9 * i + 3 * size_t(k) + 2] = p[k].z;
      idx[3 * i + size_t(k)] = unsigned(3 * i + size_t(k));
    }
  }
  rtcCommitGeometry(g);
  rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(scene);
  return scene;
}

void ToEmbree(const ray3& r, RTCRay& e) {
  e.org_x = r.origin.x;
  e.org_y = r.origin.y;
  e.org_z = r.origin.z;
  e.dir_x = r.dir.x;
  e.dir_y = r.dir.y;
  e.dir_z = r.dir.z;
  e.tnear = r.tMin;
  e.tfar = r.tMax;
  e.time = 0.0f;
  e.mask = 0xFFFFFFFFu;
  e.id = 0;
  e.flags = 0;
}

// What a query found: t (infinity for a miss; 0 or 1 for any-hit queries).
using Answers = std::vector<float>;

struct Rays {
  std::vector<ray3> rays;
  bool anyHit = false;
};

struct Case {
  std::string name;
  std::vector<triangle3> triangles;
  std::unique_ptr<Accel> accel;
  RTCScene embree = nullptr;
  Rays primary, shadow, diffuse;
};

ray3 CameraRayAt(const View& view, int w, int h, int x, int y) {
  return CameraRay(view, w, h, float(x) + 0.5f, float(y) + 0.5f);
}

void MakeRays(Case& c, const Camera& camera) {
  const int w = bench::Smoke() ? 192 : 1920, h = bench::Smoke() ? 108 : 1080;
  const View view = MakeView(camera, w, h);
  // 4x4 blocks, row of blocks after row of blocks; within a block rows of 4.
  for (int by = 0; by < h; by += 4)
    for (int bx = 0; bx < w; bx += 4)
      for (int y = by; y < by + 4; ++y)
        for (int x = bx; x < bx + 4; ++x) {
          ray3 r = CameraRayAt(view, w, h, x, y);
          r.tMin = 0.0f;
          r.tMax = std::numeric_limits<float>::infinity();
          c.primary.rays.push_back(r);
        }
  const aabb3 box = aabb3::FromPoints(std::span<const point3>(
      reinterpret_cast<const point3*>(c.triangles.data()), c.triangles.size() * 3));
  const float diag = (box.max - box.min).Mag();
  const point3 fwd = (camera.target - camera.eye).Normalized();
  const point3 right = (camera.up ^ fwd).Normalized();
  const point3 light = camera.eye + (right * 0.2f + camera.up.Normalized() * 0.3f) * diag * 0.2f;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::vector<hit3> hits(c.primary.rays.size());
  c.accel->Intersect(c.primary.rays, hits);
  c.shadow.anyHit = true;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (!std::isfinite(hits[i].t)) continue;
    const ray3& r = c.primary.rays[i];
    const point3 p = r.At(hits[i].t);
    c.shadow.rays.emplace_back(p, light - p, 1e-4f, 1.0f - 1e-4f);
    point3 n = hits[i].normal.Normalized();
    if (Dot(n, r.dir) > 0.0f) n = -n;
    const point3 t = (std::abs(n.x) > 0.5f ? point3(0, 1, 0) : point3(1, 0, 0)) ^ n;
    const point3 tu = t.Normalized(), tv = n ^ tu;
    const float a = 2.0f * kPi * u01(rng), rad = std::sqrt(u01(rng));
    const point3 d = tu * (rad * std::cos(a)) + tv * (rad * std::sin(a)) +
                     n * std::sqrt(std::max(0.0f, 1.0f - rad * rad));
    c.diffuse.rays.emplace_back(p, d, 1e-4f * diag);
  }
}

struct Spec {
  std::string name, path;
};

// The scenes whose files are here (scripts/fetch-data fetches them).
const std::vector<Spec>& Specs() {
  static const std::vector<Spec> specs = [] {
    std::vector<Spec> v;
    const std::string bunny = kData + "/usr/share/glmark2/models/bunny.obj";
    if (std::filesystem::exists(bunny)) v.push_back({"bunny", bunny});
    if (std::filesystem::exists(kMaps))
      for (const char* level : {"ctf_inyard", "oa_dm1", "oa_spirit3"})
        v.push_back({level, kMaps + ":maps/" + level + ".bsp"});
    return v;
  }();
  return specs;
}

std::vector<Case>& Cases() {
  static std::vector<Case> cases = [] {
    std::vector<Case> v;
    for (const Spec& spec : Specs()) {
      SceneLoadOptions o;
      o.quake3.loadTextures = false;
      const Scene s = LoadScene(spec.path, o);
      Case c;
      c.name = spec.name;
      c.triangles = s.WorldTriangles();
      AccelOptions ao;
      c.accel = BuildAccel(s, Kind(), ao);
      c.embree = BuildEmbree(c.triangles, RTC_BUILD_QUALITY_HIGH);
      const Camera cam = !s.cameras.empty() ? s.cameras.front()
                                            : FramingCamera(s, 60.0f * kPi / 180.0f, 1920, 1080);
      MakeRays(c, cam);
      v.push_back(std::move(c));
    }
    return v;
  }();
  return cases;
}

ThreadPool& Pool(int threads) {
  static ThreadPool one(1), all(0);
  return threads == 1 ? one : all;
}

void RunGimbal(const Case& c, const Rays& rays, int threads, Answers* out) {
  const size_t n = rays.rays.size(), chunks = (n + kChunk - 1) / kChunk;
  ThreadPool& pool = Pool(threads);
  static thread_local std::vector<hit3> hits;
  static thread_local std::vector<uint8_t> occluded;
  pool.Run(int(chunks), [&](int task, int) {
    const size_t b = size_t(task) * kChunk, e = std::min(n, b + kChunk);
    const std::span<const ray3> span(rays.rays.data() + b, e - b);
    if (rays.anyHit) {
      occluded.resize(kChunk);
      c.accel->IntersectP(span, occluded);
      if (out)
        for (size_t i = b; i < e; ++i) (*out)[i] = occluded[i - b];
    } else {
      hits.resize(kChunk);
      c.accel->Intersect(span, hits);
      if (out)
        for (size_t i = b; i < e; ++i) (*out)[i] = hits[i - b].t;
    }
  });
}

void RunEmbree(const Case& c, const Rays& rays, int threads, int width, Answers* out) {
  const size_t n = rays.rays.size(), chunks = (n + kChunk - 1) / kChunk;
  ThreadPool& pool = Pool(threads);
  pool.Run(int(chunks), [&](int task, int) {
    const size_t b = size_t(task) * kChunk, e = std::min(n, b + kChunk);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    if (rays.anyHit) {
      for (size_t i = b; i < e; ++i) {
        RTCRay r;
        ToEmbree(rays.rays[i], r);
        rtcOccluded1(c.embree, &ctx, &r);
        if (out) (*out)[i] = r.tfar < 0.0f ? 1.0f : 0.0f;
      }
      return;
    }
    if (width == 1) {
      for (size_t i = b; i < e; ++i) {
        RTCRayHit rh;
        ToEmbree(rays.rays[i], rh.ray);
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(c.embree, &ctx, &rh);
        if (out)
          (*out)[i] = rh.hit.geomID == RTC_INVALID_GEOMETRY_ID
                          ? std::numeric_limits<float>::infinity()
                          : rh.ray.tfar;
      }
      return;
    }
    // Packets of 8 or 16 consecutive rays (4x2 or 4x4 pixels of a block).
    alignas(64) RTCRayHit16 p;
    alignas(64) int valid[16];
    for (size_t i = b; i < e; i += size_t(width)) {
      const size_t m = std::min(size_t(width), e - i);
      for (size_t k = 0; k < size_t(width); ++k) {
        valid[k] = k < m ? -1 : 0;
        const ray3& r = rays.rays[i + std::min(k, m - 1)];
        p.ray.org_x[k] = r.origin.x;
        p.ray.org_y[k] = r.origin.y;
        p.ray.org_z[k] = r.origin.z;
        p.ray.dir_x[k] = r.dir.x;
        p.ray.dir_y[k] = r.dir.y;
        p.ray.dir_z[k] = r.dir.z;
        p.ray.tnear[k] = r.tMin;
        p.ray.tfar[k] = r.tMax;
        p.ray.time[k] = 0.0f;
        p.ray.mask[k] = 0xFFFFFFFFu;
        p.ray.id[k] = 0;
        p.ray.flags[k] = 0;
        p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        p.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      }
      if (width == 8) {
        // RTCRayHit8 has the layout of the first halves of RTCRayHit16's arrays only field
        // by field, so it is filled separately.
        alignas(32) RTCRayHit8 p8;
        alignas(32) int valid8[8];
        for (int k = 0; k < 8; ++k) {
          valid8[k] = valid[k];
          p8.ray.org_x[k] = p.ray.org_x[k];
          p8.ray.org_y[k] = p.ray.org_y[k];
          p8.ray.org_z[k] = p.ray.org_z[k];
          p8.ray.dir_x[k] = p.ray.dir_x[k];
          p8.ray.dir_y[k] = p.ray.dir_y[k];
          p8.ray.dir_z[k] = p.ray.dir_z[k];
          p8.ray.tnear[k] = p.ray.tnear[k];
          p8.ray.tfar[k] = p.ray.tfar[k];
          p8.ray.time[k] = 0.0f;
          p8.ray.mask[k] = 0xFFFFFFFFu;
          p8.ray.id[k] = 0;
          p8.ray.flags[k] = 0;
          p8.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
          p8.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect8(valid8, c.embree, &ctx, &p8);
        for (int k = 0; k < 8; ++k) {
          p.hit.geomID[k] = p8.hit.geomID[k];
          p.ray.tfar[k] = p8.ray.tfar[k];
        }
      } else {
        rtcIntersect16(valid, c.embree, &ctx, &p);
      }
      if (out)
        for (size_t k = 0; k < m; ++k)
          (*out)[i + k] = p.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID
                              ? std::numeric_limits<float>::infinity()
                              : p.ray.tfar[k];
    }
  });
}

const Rays& RaysOf(const Case& c, int kind) {
  return kind == 0 ? c.primary : kind == 1 ? c.shadow : c.diffuse;
}
const char* kKinds[] = {"primary", "shadow", "diffuse"};

// width 0: gimbal; 1, 8, 16: Embree's single rays or packets.
void Trace(benchmark::State& state, size_t scene, int kind, int threads, int width) {
  const Case& c = Cases()[scene];
  const Rays& rays = RaysOf(c, kind);
  for (auto _ : state) {
    if (width == 0) {
      RunGimbal(c, rays, threads, nullptr);
    } else {
      RunEmbree(c, rays, threads, width, nullptr);
    }
  }
  state.counters["Mrays/s"] = benchmark::Counter(
      double(rays.rays.size()) * 1e-6 * double(state.iterations()), benchmark::Counter::kIsRate);
}

void Build(benchmark::State& state, size_t scene, int who) {
  const Case& c = Cases()[scene];
  Scene s;
  Mesh m;
  for (const triangle3& t : c.triangles)
    for (const point3& p : {t.a, t.b, t.c}) {
      m.indices.push_back(uint32_t(m.positions.size()));
      m.positions.push_back(p);
    }
  s.meshes.push_back(std::move(m));
  s.instances.push_back({0, matrix4::Identity});
  for (auto _ : state) {
    if (who == 0) {
      const auto a = BuildAccel(s, Kind());
      benchmark::DoNotOptimize(a->Stats().nodes);
    } else {
      RTCScene e =
          BuildEmbree(c.triangles, who == 1 ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);
      rtcReleaseScene(e);
    }
  }
}

// The text's experiment (bench/bsp_bench.cpp draws the same scene).
struct Experiment {
  Scene scene;
  std::unique_ptr<Accel> brute, fast, bsp;
  std::vector<ray3> sample;
};

const Experiment& TheExperiment() {
  static const Experiment e = [] {
    Experiment x;
    // One mesh in world space, as bench/bsp_bench.cpp traces it: every back end then tests the
    // same triangles and gives brute force's hits to the bit (instances placed by other
    // matrices are tested in their meshes' space, within rounding).
    Mesh world;
    for (const triangle3& t : bench::TextExperimentScene().WorldTriangles())
      for (const point3& p : {t.a, t.b, t.c}) {
        world.indices.push_back(uint32_t(world.positions.size()));
        world.positions.push_back(p);
      }
    x.scene.meshes.push_back(std::move(world));
    x.scene.instances.push_back({0, matrix4::Identity});
    x.brute = BuildAccel(x.scene, AccelKind::Brute);
    x.fast = BuildAccel(x.scene, Kind());
    x.bsp = BuildAccel(x.scene, AccelKind::Bsp);
    Camera cam;
    cam.eye = point3(2.5f, 2.2f, -4.5f);
    cam.target = point3(0.4f, 0.6f, 0.0f);
    cam.fovX = 60.0f * kPi / 180.0f;
    const int w = 640, h = 480;
    const View view = MakeView(cam, w, h);
    const size_t want = bench::Smoke() ? 64 : 2048, step = size_t(w * h) / want;
    for (size_t i = step / 2; i < size_t(w * h) && x.sample.size() < want; i += step) {
      ray3 r = CameraRayAt(view, w, h, int(i % size_t(w)), int(i / size_t(w)));
      r.tMin = 0.0f;
      r.tMax = std::numeric_limits<float>::infinity();
      x.sample.push_back(r);
    }
    return x;
  }();
  return e;
}

void TraceExperiment(benchmark::State& state, int which) {
  const Experiment& e = TheExperiment();
  const Accel& a = which == 0 ? *e.brute : which == 1 ? *e.fast : *e.bsp;
  size_t hits = 0;
  for (auto _ : state)
    for (const ray3& r : e.sample) hits += a.Intersect(r).has_value();
  benchmark::DoNotOptimize(hits);
}

bool Validate() {
  bool ok = true;
  std::printf("gimbal's back end: %s\n", ToString(Kind()));
  for (const Case& c : Cases()) {
    const AccelStats& s = c.accel->Stats();
    std::printf("%s: %zu triangles; gimbal %s: %zu nodes, depth %zu, %.1f MB, built in %.0f ms\n",
                c.name.c_str(), c.triangles.size(), ToString(s.kind), s.nodes, s.maxDepth,
                double(s.bytes) / 1e6, s.buildMs);
    for (int kind = 0; kind < 3; ++kind) {
      const Rays& rays = RaysOf(c, kind);
      const size_t n = rays.rays.size();
      Answers g(n), e(n);
      RunGimbal(c, rays, 0, &g);
      RunEmbree(c, rays, 0, 1, &e);
      size_t differ = 0, hits = 0, slipped = 0;
      for (size_t i = 0; i < n; ++i) {
        hits += std::isfinite(g[i]) && g[i] > 0.0f;
        const bool same =
            rays.anyHit ? g[i] == e[i] : (g[i] == e[i] || std::abs(g[i] - e[i]) <= 1e-4f * e[i]);
        if (same) continue;
        // Embree's default (not RTC_SCENE_FLAG_ROBUST) test lets some rays slip between two
        // triangles through their shared edge; gimbal's watertight one hits one of them. Those
        // are counted apart: gimbal's hit is nearer and on an edge of its triangle.
        const auto h = c.accel->Intersect(rays.rays[i]);
        const bool nearer = rays.anyHit ? g[i] > e[i] : g[i] < e[i];
        if (h && nearer && std::min({h->u, h->v, 1.0f - h->u - h->v}) < 1e-4f) {
          ++slipped;
        } else {
          ++differ;
          if (std::getenv("GIMBAL_BENCH_SHOW"))
            std::printf("    ray %zu: gimbal %.9g, Embree %.9g\n", i, double(g[i]), double(e[i]));
        }
      }
      // Packets answer as single rays do.
      size_t packetsDiffer = 0;
      if (kind == 0)
        for (int width : {8, 16}) {
          Answers p(n);
          RunEmbree(c, rays, 0, width, &p);
          for (size_t i = 0; i < n; ++i) packetsDiffer += !(p[i] == e[i]);
        }
      const bool pass = differ * 10000 <= n && packetsDiffer * 10000 <= 2 * n;
      std::printf(
          "  %-8s %9zu rays, %9zu %s; Embree slips through an edge on %zu, differs on %zu%s%s\n",
          kKinds[kind], n, hits, rays.anyHit ? "blocked" : "hits", slipped, differ,
          kind == 0 ? (", packets on " + std::to_string(packetsDiffer)).c_str() : "",
          pass ? "" : "  <- too many");
      ok = ok && pass && n > 0;
    }
  }
  const Experiment& x = TheExperiment();
  size_t same = 0;
  for (const ray3& r : x.sample) {
    const auto a = x.brute->Intersect(r), b = x.fast->Intersect(r), c = x.bsp->Intersect(r);
    same += a.has_value() == b.has_value() && a.has_value() == c.has_value() &&
            (!a || (a->t == b->t && a->t == c->t && a->primitive == b->primitive));
  }
  std::printf("experiment: %zu triangles, %zu of %zu rays give brute force's hit to the bit\n",
              x.scene.TriangleCount(), same, x.sample.size());
  return ok && same == x.sample.size() && !Cases().empty();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<gimbal::bench::Ratio> ratios;
  auto reg = [](const std::string& name, auto&&... args) {
    return benchmark::RegisterBenchmark(name.c_str(), args...)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(1);
  };
  // Loading the scenes is part of the validation, before this; registration only needs names.
  const int all = gimbal::AvailableCores();
  for (size_t s = 0; s < Specs().size(); ++s) {
    const std::string sc = Specs()[s].name;
    for (int kind = 0; kind < 3; ++kind)
      for (int threads : {1, all}) {
        const std::string base = sc + "/" + kKinds[kind] + "/t" + std::to_string(threads);
        reg(base + "/gimbal", Trace, s, kind, threads, 0);
        reg(base + "/embree1", Trace, s, kind, threads, 1);
        ratios.push_back(
            {base + ": gimbal / rtcIntersect1", base + "/gimbal", base + "/embree1", 1.0});
        if (kind == 0) {
          reg(base + "/embree8", Trace, s, kind, threads, 8);
          reg(base + "/embree16", Trace, s, kind, threads, 16);
          ratios.push_back(
              {base + ": gimbal / rtcIntersect8", base + "/gimbal", base + "/embree8", 1.0});
          ratios.push_back(
              {base + ": gimbal / rtcIntersect16", base + "/gimbal", base + "/embree16", 1.0});
        }
      }
    reg(sc + "/build/gimbal", Build, s, 0);
    reg(sc + "/build/embree_high", Build, s, 1);
    reg(sc + "/build/embree_medium", Build, s, 2);
    ratios.push_back({sc + " build: gimbal / Embree HIGH", sc + "/build/gimbal",
                      sc + "/build/embree_high", 1.0});
    ratios.push_back({sc + " build: gimbal / Embree MEDIUM", sc + "/build/gimbal",
                      sc + "/build/embree_medium", 0.0});
  }
  benchmark::RegisterBenchmark("experiment/brute_force", TraceExperiment, 0)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(1);
  benchmark::RegisterBenchmark("experiment/default", TraceExperiment, 1)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("experiment/bsp", TraceExperiment, 2)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  ratios.push_back({"the text's experiment, 2,048 rays: default back end / brute force",
                    "experiment/default", "experiment/brute_force", 0.0});
  ratios.push_back({"the text's experiment, 2,048 rays: BSP / brute force (the text: 1/120)",
                    "experiment/bsp", "experiment/brute_force", 1.0 / 120.0});
  return gimbal::bench::RunAndReport(argc, argv, Validate, ratios);
}
