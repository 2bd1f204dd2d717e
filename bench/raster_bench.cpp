// bench/raster: gimbal's rasterizer against Mesa's llvmpipe (OSMesa, fixed-function OpenGL) on
// the same scene, size, shading and thread count (2), both images checked against each other:
//   bunny       the Stanford bunny at 1920x1080, Gouraud, one directional light;
//   ctf_inyard  the biggest Quake III level from its first spawn point at 1920x1080, textured
//               with lightmaps;
//   trivial     one small triangle at 1920x1080 against the memory-bandwidth cost of clearing
//               a colour and a depth buffer and writing the frame (std::fill of both).
// Times are per frame; Mesa's include glFinish, gimbal's the whole Render call. The bunny is
// also drawn by gimbal with 1 and 4 threads, and the "loaded" cases draw the same frames while a
// thread of this program spins on one core, as another program would take it: the renderers
// must not slow down with more threads than the free cores.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <thread>

#include "bench_util.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/raster/renderer.hpp"
#include "osmesa/osmesa_peer.hpp"

namespace {

using namespace gimbal;

constexpr int kThreads = 2;                  // both renderers, unless a case says otherwise
constexpr int kGimbalThreads[] = {1, 2, 4};  // the bunny's thread counts
const std::string kBunny = GIMBAL_DATA_DIR "/usr/share/glmark2/models/bunny.obj";
const std::string kLevel =
    GIMBAL_DATA_DIR "/usr/share/games/openarena/baseoa/pak1-maps.pk3:maps/ctf_inyard.bsp";

int Width() { return bench::Smoke() ? 320 : 1920; }
int Height() { return bench::Smoke() ? 180 : 1080; }

// One workload: the scene, its camera and lights, and both renderers ready to draw it.
struct Case {
  Scene scene;
  View view;
  std::vector<Light> lights;
  color4 ambient;
  std::map<int, std::unique_ptr<Renderer>> gimbal;  // by thread count
  std::unique_ptr<peers::OsmesaRenderer> mesa;
  peers::MesaView mesaView;
  Image image;

  void Prepare(Shading shading, const Camera& camera) {
    RenderOptions o;
    o.width = Width();
    o.height = Height();
    o.shading = shading;
    for (int threads : kGimbalThreads) {
      o.threads = threads;
      gimbal[threads] = std::make_unique<Renderer>(o);
    }
    view = MakeView(camera, o.width, o.height);
    mesa = std::make_unique<peers::OsmesaRenderer>(o.width, o.height, kThreads);
    mesa->Upload(scene);
    mesa->SetLights(lights, ambient);
    mesaView.view = view.view;
    mesaView.projection = view.projection;
  }
  void DrawGimbal(int threads = kThreads) {
    gimbal.at(threads)->Render(scene, view, lights, ambient, image);
  }
  void DrawMesa() { mesa->Draw(mesaView); }
};

Case& Bunny() {
  static Case c = [] {
    Case k;
    k.scene = LoadScene(kBunny);
    Light sun;
    sun.direction = point3(0.3f, -0.5f, 1.0f);
    k.lights = {sun};
    k.ambient = color4(0.1f, 0.1f, 0.1f, 1);
    k.Prepare(Shading::Gouraud, FramingCamera(k.scene, 50.0f * std::numbers::pi_v<float> / 180.0f,
                                              Width(), Height()));
    return k;
  }();
  return c;
}

Case& Level() {
  static Case c = [] {
    Case k;
    k.scene = LoadScene(kLevel);
    k.ambient = color4(0, 0, 0, 1);  // lightmapped: the lights are baked
    k.Prepare(Shading::Gouraud, k.scene.cameras.front());
    return k;
  }();
  return c;
}

Case& Trivial() {
  static Case c = [] {
    Case k;
    Mesh m;
    m.positions = {point3(-0.1f, -0.1f, 2), point3(0, 0.1f, 2), point3(0.1f, -0.1f, 2)};
    m.normals.assign(3, point3(0, 0, -1));
    m.indices = {0, 1, 2};
    k.scene.meshes.push_back(m);
    k.scene.instances.push_back({0, matrix4::Identity});
    Light l;
    k.lights = {l};
    k.ambient = color4(0.1f, 0.1f, 0.1f, 1);
    Camera cam;
    cam.eye = point3(0, 0, 0);
    cam.target = point3(0, 0, 1);
    k.Prepare(Shading::Gouraud, cam);
    return k;
  }();
  return c;
}

// Frames of one case through one renderer (gimbal with `threads`, or llvmpipe for 0), with the
// triangle rate; `loaded`: while a BusyCore spins.
void Draw(benchmark::State& state, Case& (*get)(), int threads, bool loaded) {
  Case& c = get();
  std::unique_ptr<bench::BusyCore> busy;
  if (loaded) busy = std::make_unique<bench::BusyCore>();
  for (auto _ : state) {
    if (threads > 0) {
      c.DrawGimbal(threads);
    } else {
      c.DrawMesa();
    }
  }
  state.counters["Mtris/s"] = benchmark::Counter(double(c.scene.TriangleCount()) * 1e-6,
                                                 benchmark::Counter::kIsIterationInvariantRate);
}
// Clearing a colour and a depth buffer and writing the frame: the floor for any frame.
void TrivialClearAndWrite(benchmark::State& state) {
  const size_t n = size_t(Width()) * size_t(Height());
  std::vector<uint32_t> colour(n);
  std::vector<float> depth(n);
  for (auto _ : state) {
    std::fill(depth.begin(), depth.end(), 1.0f);
    std::fill(colour.begin(), colour.end(), 0xFF000000u);
    benchmark::DoNotOptimize(colour.data());
    benchmark::DoNotOptimize(depth.data());
    benchmark::ClobberMemory();
  }
}

void RegisterAll() {
  auto add = [](const std::string& name, auto fn, auto... args) {
    benchmark::RegisterBenchmark(name.c_str(), fn, args...)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  };
  for (const bool loaded : {false, true}) {
    const std::string prefix = loaded ? "loaded_" : "";
    for (int threads : kGimbalThreads)
      add(prefix + "bunny/gimbal" + (threads == kThreads ? "" : "_t" + std::to_string(threads)),
          Draw, Bunny, threads, loaded);
    add(prefix + "bunny/llvmpipe", Draw, Bunny, 0, loaded);
    add(prefix + "ctf_inyard/gimbal", Draw, Level, kThreads, loaded);
    add(prefix + "ctf_inyard/llvmpipe", Draw, Level, 0, loaded);
  }
  add("trivial/gimbal", Draw, Trivial, kThreads, false);
  add("trivial/clear_and_write", TrivialClearAndWrite);
}

// Both renderers drew the same picture: PSNR over the whole frame.
bool Validate() {
  if (!std::filesystem::exists(GIMBAL_DATA_DIR "/usr/share/glmark2/models/bunny.obj")) {
    std::fprintf(stderr, "bench/raster: test data missing: run scripts/fetch-data\n");
    return false;
  }
  bool ok = true;
  auto check = [&](const char* name, Case& c, double minimum) {
    // Every thread count draws the same bytes.
    c.DrawGimbal(kGimbalThreads[0]);
    const Image first = c.image;
    for (int threads : kGimbalThreads) {
      c.DrawGimbal(threads);
      if (c.image.pixels != first.pixels) {
        std::printf("%-11s gimbal's image with %d threads differs from that with %d\n", name,
                    threads, kGimbalThreads[0]);
        ok = false;
      }
    }
    c.DrawGimbal();
    c.DrawMesa();
    const double psnr = peers::Psnr(c.image, c.mesa->Read());
    std::printf("%-11s %zu triangles, %dx%d, PSNR gimbal vs %s: %.1f dB (need %.0f)\n", name,
                c.scene.TriangleCount(), Width(), Height(), c.mesa->RendererName().c_str(), psnr,
                minimum);
    ok = ok && psnr >= minimum;
  };
  check("bunny", Bunny(), 40.0);
  check("ctf_inyard", Level(), 30.0);
  check("trivial", Trivial(), 40.0);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  RegisterAll();
  return gimbal::bench::RunAndReport(
      argc, argv, Validate,
      {{"bunny 1920x1080 Gouraud, 2 threads: gimbal / llvmpipe", "bunny/gimbal", "bunny/llvmpipe",
        1.0 / 3.0},
       {"ctf_inyard 1920x1080 textured, 2 threads: gimbal / llvmpipe", "ctf_inyard/gimbal",
        "ctf_inyard/llvmpipe", 1.0 / 3.0},
       {"trivial frame: gimbal / clear and write", "trivial/gimbal", "trivial/clear_and_write",
        2.0},
       {"bunny, quiet: gimbal 2 threads / 1 thread", "bunny/gimbal", "bunny/gimbal_t1", 0.65},
       {"bunny, quiet: gimbal 4 threads / 1 thread", "bunny/gimbal_t4", "bunny/gimbal_t1", 0.0},
       {"bunny, one core busy: gimbal 2 threads / 1 thread", "loaded_bunny/gimbal",
        "loaded_bunny/gimbal_t1", 1.0},
       {"bunny, one core busy: gimbal 4 threads / 1 thread", "loaded_bunny/gimbal_t4",
        "loaded_bunny/gimbal_t1", 1.15},
       {"bunny, one core busy, 2 threads: gimbal / llvmpipe", "loaded_bunny/gimbal",
        "loaded_bunny/llvmpipe", 0.0},
       {"bunny, llvmpipe 2 threads: one core busy / quiet", "loaded_bunny/llvmpipe",
        "bunny/llvmpipe", 0.0},
       {"bunny, gimbal 2 threads: one core busy / quiet", "loaded_bunny/gimbal", "bunny/gimbal",
        0.0},
       {"ctf_inyard, one core busy, 2 threads: gimbal / llvmpipe", "loaded_ctf_inyard/gimbal",
        "loaded_ctf_inyard/llvmpipe", 0.0}});
}
