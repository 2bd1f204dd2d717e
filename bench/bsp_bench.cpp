// bench/bsp: the polygon BSP tree against the brute-force loop over every triangle, the text's
// experiment (a frame of rays through a scene of about 15,000 triangles: the text reports 90
// minutes brute force against 45 seconds with the tree, 120x), and the tree's build on the
// bunny and ctf_inyard.
//
// The frame is 640x480 primary rays from a camera looking at a teapot (tessellation 14), a
// torus and a floor: 14,738 triangles. Brute force on a whole frame would take minutes, so both
// sides trace the same 2,048 of the frame's rays (a regular sample of its pixels) and the ratio
// is of the same work; the whole frame through the tree is timed too, for the frame's time.
// The "loaded" cases trace while a thread of this program spins on one core.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench_util.hpp"
#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/io/mesh_file.hpp"
#include "gimbal/io/quake3.hpp"

namespace {

using namespace gimbal;

const std::string kData = GIMBAL_DATA_DIR;
const std::string kBunny = kData + "/usr/share/glmark2/models/bunny.obj";
const std::string kLevel =
    kData + "/usr/share/games/openarena/baseoa/pak1-maps.pk3:maps/ctf_inyard.bsp";

struct Experiment {
  std::vector<triangle3> triangles;
  BspTree tree;
  std::vector<ray3> frame;   // every pixel's primary ray
  std::vector<ray3> sample;  // the rays both sides trace
};

const Experiment& TheExperiment() {
  static const Experiment e = [] {
    Experiment x;
    x.triangles = bench::TextExperimentScene().WorldTriangles();
    x.tree = BspTree::Build(x.triangles);
    const int w = bench::Smoke() ? 160 : 640, h = bench::Smoke() ? 120 : 480;
    // The seed's camera: eye, target, horizontal field of view of 60 degrees.
    const point3 eye(2.5f, 2.2f, -4.5f), target(0.4f, 0.6f, 0.0f);
    const point3 fwd = (target - eye).Normalized();
    const point3 right = (point3(0, 1, 0) ^ fwd).Normalized(), up = fwd ^ right;
    const float tanX = std::tan(0.5f * 60.0f * 3.14159265f / 180.0f),
                tanY = tanX * float(h) / float(w);
    for (int y = 0; y < h; ++y) {
      for (int px = 0; px < w; ++px) {
        const float sx = (2.0f * (float(px) + 0.5f) / float(w) - 1.0f) * tanX;
        const float sy = (1.0f - 2.0f * (float(y) + 0.5f) / float(h)) * tanY;
        x.frame.emplace_back(eye, fwd + right * sx + up * sy);
      }
    }
    const size_t want = bench::Smoke() ? 64 : 2048, step = x.frame.size() / want;
    for (size_t i = step / 2; i < x.frame.size() && x.sample.size() < want; i += step)
      x.sample.push_back(x.frame[i]);
    return x;
  }();
  return e;
}

std::optional<hit3> BruteForce(std::span<const triangle3> tris, const ray3& r) {
  const WatertightRay w(r);
  std::optional<hit3> best;
  for (size_t i = 0; i < tris.size(); ++i) {
    std::optional<hit3> h = Intersect(r, w, tris[i]);
    if (h && (!best || h->t < best->t)) {
      h->primitive = uint32_t(i);
      best = h;
    }
  }
  return best;
}

enum class Side { Tree, Brute };

void Trace(benchmark::State& state, Side side, bool whole, bool loaded) {
  const Experiment& e = TheExperiment();
  std::unique_ptr<bench::BusyCore> busy;
  if (loaded) busy = std::make_unique<bench::BusyCore>();
  const std::vector<ray3>& rays = whole ? e.frame : e.sample;
  size_t hits = 0;
  for (auto _ : state) {
    for (const ray3& r : rays) {
      const bool hit = side == Side::Tree ? e.tree.Intersect(r).has_value()
                                          : BruteForce(e.triangles, r).has_value();
      hits += hit;
    }
  }
  benchmark::DoNotOptimize(hits);
  state.counters["rays"] = double(rays.size());
}

struct Built {
  std::vector<triangle3> triangles;
  std::string name;
};

const std::vector<Built>& BuildInputs() {
  static const std::vector<Built> inputs = [] {
    std::vector<Built> v;
    if (std::filesystem::exists(kBunny))
      v.push_back({LoadMeshFile(kBunny).WorldTriangles(), "bunny"});
    Quake3Options o;
    o.loadTextures = false;
    if (std::filesystem::exists(kLevel.substr(0, kLevel.find(':'))))
      v.push_back({LoadQuake3(kLevel, o).WorldTriangles(), "ctf_inyard"});
    return v;
  }();
  return inputs;
}

void BuildTree(benchmark::State& state, size_t input) {
  const Built& b = BuildInputs()[input];
  for (auto _ : state) {
    BspTree t = BspTree::Build(b.triangles);
    benchmark::DoNotOptimize(t.Stats().nodes);
  }
}

bool Validate() {
  const Experiment& e = TheExperiment();
  size_t same = 0, hits = 0;
  for (const ray3& r : e.sample) {
    const auto a = e.tree.Intersect(r), b = BruteForce(e.triangles, r);
    hits += b.has_value();
    same +=
        a.has_value() == b.has_value() && (!a || (a->t == b->t && a->primitive == b->primitive));
  }
  const BspStats& s = e.tree.Stats();
  std::printf(
      "experiment: %zu triangles, tree of %zu nodes (depth %zu, %zu splits) in %.0f ms; "
      "%zu of %zu sampled rays (%zu hits) give brute force's hit to the bit\n",
      e.triangles.size(), s.nodes, s.maxDepth, s.splits, s.buildMs, same, e.sample.size(), hits);
  for (const Built& b : BuildInputs()) {
    const BspTree t = BspTree::Build(b.triangles);
    const BspStats& st = t.Stats();
    std::printf(
        "%s: %zu triangles -> %zu nodes, depth %zu, %zu pieces (+%.0f%% from %zu splits), "
        "%zu empty and %zu solid leaves, %s\n",
        b.name.c_str(), st.polygonsIn, st.nodes, st.maxDepth, st.polygonsOut,
        100.0 * double(st.splits) / double(std::max<size_t>(st.polygonsIn, 1)), st.splits,
        st.emptyLeaves, st.solidLeaves, st.closed ? "closed" : "open");
  }
  return same == e.sample.size() && hits > e.sample.size() / 2;
}

}  // namespace

int main(int argc, char** argv) {
  for (const bool loaded : {false, true}) {
    const std::string p = loaded ? "loaded_" : "";
    benchmark::RegisterBenchmark((p + "rays/bsp").c_str(), Trace, Side::Tree, false, loaded)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark((p + "rays/brute_force").c_str(), Trace, Side::Brute, false,
                                 loaded)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(1);
  }
  benchmark::RegisterBenchmark("frame/bsp", Trace, Side::Tree, true, false)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  for (size_t i = 0; i < BuildInputs().size(); ++i)
    benchmark::RegisterBenchmark(("build/" + BuildInputs()[i].name).c_str(), BuildTree, i)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(1);
  return gimbal::bench::RunAndReport(
      argc, argv, Validate,
      {{"the text's experiment, 2,048 rays of a frame, 14,738 triangles: BSP / brute force "
        "(target 1/1000)",
        "rays/bsp", "rays/brute_force", 0.001},
       {"the same, one core busy: BSP / brute force", "loaded_rays/bsp", "loaded_rays/brute_force",
        0.001}});
}
