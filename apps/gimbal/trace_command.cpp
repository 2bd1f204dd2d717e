// `gimbal trace SCENE --out FILE.png|FILE.pfm`: the ray tracer from the command line, with the
// camera, lights, size and threads of `gimbal render` (frame_options.hpp).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "frame_options.hpp"
#include "gimbal/io/image.hpp"
#include "gimbal/rt/accel.hpp"
#include "gimbal/rt/tracer.hpp"

namespace gimbal::cli {
// Named after the file: the command line builds as one unity source.
namespace trace_command {
namespace {

// --aov names, in the order of kAovBits.
const std::vector<std::string> kAovNames = {"color", "depth", "normal", "triangle", "ao"};
const uint32_t kAovBits[] = {kAovColor, kAovDepth, kAovNormal, kAovTriangle, kAovAo};
const std::vector<std::string> kFilterNames = {"box", "tent"};
static_assert(int(PixelFilter::Box) == 0 && int(PixelFilter::Tent) == 1);

struct Options {
  std::string scene, out, stats, accel = "auto";
  FrameOptions view;
  int aov = 0, spp = 1, maxDepth = 5, aoSamples = 16;
  PixelFilter filter = PixelFilter::Box;
  float zNear = 0.0f, zFar = std::numeric_limits<float>::infinity(), aoRadius = 0.0f;
  std::vector<int> crop;
  bool quiet = false, noShadows = false;
};

// Set by SIGINT while a frame is traced: the tracer starts no more tiles.
std::atomic<bool> gInterrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free);
extern "C" void OnInterrupt(int) { gInterrupted.store(true); }

// The accelerator names ParseAccelKind knows: every kind until ToString stops naming one.
std::string AccelNames() {
  std::string names;
  for (int i = 0; i < 64; ++i) {
    const std::string name = ToString(AccelKind(i));
    if (name == "?") break;
    names += (names.empty() ? "" : "|") + name;
  }
  return names;
}

CLI::Validator AccelChoice() {
  return CLI::Validator(
      [](std::string& s) {
        if (ParseAccelKind(s)) return std::string();
        return "'" + s + "' is not one of " + AccelNames();
      },
      AccelNames());
}

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// An id's colour for the triangle PNG: bytes from a hash, never black.
uint32_t IdColor(uint32_t id) {
  uint32_t h = id * 0x9E3779B1u;
  h ^= h >> 15;
  h *= 0x85EBCA77u;
  h ^= h >> 13;
  return (h | 0x00404040u) | 0xFF000000u;
}

uint8_t Byte(float v) { return uint8_t(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f); }
uint32_t Grey(float g) {
  const uint32_t b = Byte(g);
  return b | (b << 8) | (b << 16) | 0xFF000000u;
}

// The nearest and farthest hit of a depth image, for its PNG's grey scale (a crop's PNG is
// scaled by its own hits; the PFM holds the distances themselves).
void DepthRange(const ImageF& depth, float& lo, float& hi) {
  lo = std::numeric_limits<float>::infinity();
  hi = 0.0f;
  for (const float d : depth.data) {
    if (!(d > 0.0f)) continue;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  if (!(hi > 0.0f)) lo = hi = 1.0f;
  if (!(hi > lo)) hi = lo * 2.0f;
}

void Write(const Options& o, const TraceImages& im) {
  const bool pfm = EndsWith(o.out, ".pfm");
  const uint32_t aov = kAovBits[o.aov];
  if (aov == kAovColor) {
    if (!pfm) return WritePng(o.out, im.color);
    ImageF f(im.color.width, im.color.height, 3);
    for (int y = 0; y < f.height; ++y)
      for (int x = 0; x < f.width; ++x) {
        const color4 c = Image::UnpackRgba8(im.color.At(x, y));
        f.At(x, y, 0) = c.r;
        f.At(x, y, 1) = c.g;
        f.At(x, y, 2) = c.b;
      }
    return WritePfm(o.out, f);
  }
  const ImageF& f = aov == kAovDepth      ? im.depth
                    : aov == kAovNormal   ? im.normal
                    : aov == kAovTriangle ? im.triangle
                                          : im.ao;
  if (pfm) {
    if (f.channels == 1 || f.channels == 3) return WritePfm(o.out, f);
  }
  Image png(f.width, f.height);
  float lo = 0.0f, hi = 1.0f;
  if (aov == kAovDepth) DepthRange(f, lo, hi);
  const float logSpan = std::log(hi / lo);
  for (int y = 0; y < f.height; ++y) {
    for (int x = 0; x < f.width; ++x) {
      uint32_t& p = png.At(x, y);
      if (aov == kAovDepth) {
        // Near bright, far dark on a log scale from the nearest hit to the farthest; misses
        // black.
        const float d = f.At(x, y);
        p = d > 0.0f ? Grey(1.0f - 0.85f * std::clamp(std::log(std::max(d, lo) / lo) / logSpan,
                                                      0.0f, 1.0f))
                     : 0xFF000000u;
      } else if (aov == kAovNormal) {
        const float nx = f.At(x, y, 0), ny = f.At(x, y, 1), nz = f.At(x, y, 2);
        p = nx == 0.0f && ny == 0.0f && nz == 0.0f
                ? 0xFF000000u
                : uint32_t(Byte(0.5f + 0.5f * nx)) | uint32_t(Byte(0.5f + 0.5f * ny)) << 8 |
                      uint32_t(Byte(0.5f + 0.5f * nz)) << 16 | 0xFF000000u;
      } else if (aov == kAovTriangle) {
        const float id = f.At(x, y);
        p = id >= 0.0f ? IdColor(uint32_t(id)) : 0xFF000000u;
      } else {
        p = Grey(f.At(x, y));
      }
    }
  }
  WritePng(o.out, png);
}

int Run(const Options& o) {
  const FrameOptions& v = o.view;
  const int width = v.size[0], height = v.size[1];
  if (!EndsWith(o.out, ".png") && !EndsWith(o.out, ".pfm"))
    throw Failure("--out: '" + o.out + "' must end in .png or .pfm");
  if (!(o.zNear < o.zFar)) throw Failure("--near/--far: need near < far");
  std::optional<PixelRect> crop;
  if (!o.crop.empty()) {
    const PixelRect r{o.crop[0], o.crop[1], o.crop[2], o.crop[3]};
    if (!(r.x0 < r.x1 && r.y0 < r.y1 && r.x1 <= width && r.y1 <= height))
      throw Failure("--crop: need 0 <= X0 < X1 <= " + std::to_string(width) +
                    " and 0 <= Y0 < Y1 <= " + std::to_string(height));
    crop = r;
  }
  const AccelKind kind = *ParseAccelKind(o.accel);

  SceneLoadReport report;
  const Scene scene = LoadFrameScene(o.scene, v, &report);
  const Camera camera = MakeCamera(scene, v);
  const std::vector<Light> lights = MakeLights(scene, camera, v);
  const color4 ambient = MakeAmbient(scene, v);
  const View view = MakeView(camera, width, height);

  AccelOptions ao;
  ao.threads = v.threads;
  const std::unique_ptr<Accel> accel = BuildAccel(scene, kind, ao);
  const AccelStats& as = accel->Stats();

  TraceOptions to;
  to.width = width;
  to.height = height;
  to.threads = v.threads;
  to.aovs = kAovBits[o.aov];
  to.samples = o.spp;
  to.filter = o.filter;
  to.maxDepth = o.maxDepth;
  to.shadows = !o.noShadows;
  to.background = Color(v.background);
  to.lighting.localViewer = !v.noLocalViewer;
  to.textures = !v.noTextures;
  to.tMin = o.zNear;
  to.tMax = o.zFar;
  to.aoSamples = o.aoSamples;
  if (o.aoRadius > 0.0f) to.aoRadius = o.aoRadius;
  to.crop = crop;
  Tracer tracer(to);

  // A progress line on stderr when it is a terminal; Ctrl-C stops the frame between tiles.
  const bool bar = !o.quiet && isatty(STDERR_FILENO) == 1;
  int frame = 0, lastPercent = -1;
  TraceControl control;
  control.cancel = &gInterrupted;
  if (bar)
    control.progress = [&](int done, int total) {
      const int percent = int(100.0 * done / total);
      if (percent == lastPercent) return;
      lastPercent = percent;
      std::fprintf(stderr, "\rtrace: frame %d/%d, %3d%% of %d tiles", frame + 1, v.frames, percent,
                   total);
      std::fflush(stderr);
    };
  gInterrupted = false;
  void (*previous)(int) = std::signal(SIGINT, OnInterrupt);

  TraceImages images;
  TraceStats stats;
  std::vector<double> frameMs;
  for (frame = 0; frame < v.frames; ++frame) {
    lastPercent = -1;
    stats = tracer.Render(scene, *accel, view, lights, ambient, images, &control);
    if (!stats.Complete()) break;
    frameMs.push_back(stats.ms);
  }
  std::signal(SIGINT, previous);
  if (bar) std::fprintf(stderr, "\r\033[K");

  // The colour as gimbal render shows it: levels through the game's gamma ramp.
  if (!images.color.pixels.empty()) ApplyFrameBrightness(images.color, report, v);
  Write(o, images);
  if (!stats.Complete()) {
    std::fprintf(stderr, "gimbal: interrupted: %d of %d tiles done, partial image written to %s\n",
                 stats.tilesDone, stats.tiles, o.out.c_str());
    return 130;
  }

  const double best = *std::min_element(frameMs.begin(), frameMs.end());
  const double median = Median(frameMs);
  const size_t rays = stats.rays.Total();
  const double mrays = median > 0.0 ? double(rays) / (median * 1000.0) : 0.0;
  const PixelRect rect = crop.value_or(PixelRect{0, 0, width, height});
  std::printf(
      "%s: %dx%d, %s, %d spp, %zu triangles, %s (built in %.1f ms), %d threads, frame %.2f ms "
      "best, %.2f ms median, %.2f Mrays/s\n",
      o.out.c_str(), rect.Width(), rect.Height(), kAovNames[size_t(o.aov)].c_str(), o.spp,
      as.triangles, ToString(as.kind), as.buildMs, tracer.ThreadCount(), best, median, mrays);
  if (!o.stats.empty()) {
    nlohmann::json j = {
        {"scene", o.scene},
        {"aov", kAovNames[size_t(o.aov)]},
        {"triangles", as.triangles},
        {"accel", ToString(as.kind)},
        {"accel_requested", o.accel},
        {"accel_nodes", as.nodes},
        {"accel_bytes", as.bytes},
        {"build_ms", as.buildMs},
        {"width", rect.Width()},
        {"height", rect.Height()},
        {"frame_width", width},
        {"frame_height", height},
        {"spp", o.spp},
        {"filter", kFilterNames[size_t(o.filter)]},
        {"max_depth", o.maxDepth},
        {"threads", tracer.ThreadCount()},
        {"frames", v.frames},
        {"render_ms_median", median},
        {"render_ms_min", best},
        {"primary_rays", stats.rays.primary},
        {"hits", stats.rays.hits},
        {"rays", rays},
        {"shadow_rays", stats.rays.shadow},
        {"reflection_rays", stats.rays.reflection},
        {"refraction_rays", stats.rays.refraction},
        {"ao_rays", stats.rays.ao},
        {"pass_through_rays", stats.rays.passThrough},
        {"mrays_per_s", mrays},
        {"load_ms", report.seconds * 1000.0},
    };
    std::ofstream file(o.stats);
    file << j.dump(2) << "\n";
    if (!file) throw Failure(o.stats + ": cannot write the statistics");
  }
  return 0;
}

}  // namespace
}  // namespace trace_command

Action SetupTrace(CLI::App& app) {
  using namespace trace_command;
  auto o = std::make_shared<Options>();
  app.add_option("scene", o->scene,
                 "builtin:NAME, scene.json, a mesh file, level.bsp or pak.pk3:maps/level.bsp")
      ->required();
  app.add_option("--out", o->out,
                 "FILE.png, or FILE.pfm (PF for color and normal, Pf for depth, triangle, ao)")
      ->required();
  AddFrameOptions(app, o->view, "Image size (of the full frame)");
  app.add_option("--near", o->zNear, "Rays start this far from the eye")
      ->capture_default_str()
      ->check(NonNegative());
  app.add_option("--far", o->zFar, "Rays end this far from the eye (default: infinity)")
      ->check(Positive());
  app.add_option("--aov", o->aov,
                 "color, depth (distance from the eye, 0 for a miss), normal, triangle (id, -1 "
                 "for a miss) or ao (ambient occlusion)")
      ->transform(Choice(kAovNames))
      ->default_str("color");
  app.add_option("--accel", o->accel, "Accelerator: " + AccelNames())
      ->capture_default_str()
      ->check(AccelChoice());
  app.add_option("--spp", o->spp, "Samples per pixel, stratified")
      ->capture_default_str()
      ->check(IntegerIn(1, 65536));
  app.add_option("--filter", o->filter, "Pixel filter: box or tent")
      ->transform(Choice(kFilterNames))
      ->default_str("box");
  app.add_option("--max-depth", o->maxDepth, "Reflection and refraction bounces")
      ->capture_default_str()
      ->check(IntegerIn(0, 64));
  app.add_option("--crop", o->crop, "Trace only the pixels [X0, X1) x [Y0, Y1) of the frame")
      ->delimiter(',')
      ->expected(4)
      ->check(IntegerIn(0, 16384));
  app.add_option("--ao-samples", o->aoSamples, "Ambient occlusion rays per pixel")
      ->capture_default_str()
      ->check(IntegerIn(1, 65536));
  app.add_option("--ao-radius", o->aoRadius,
                 "Ambient occlusion: how far occluders count (default: any distance)")
      ->check(Positive());
  app.add_flag("--no-shadows", o->noShadows, "No shadow rays: every light reaches every point");
  app.add_flag("--quiet", o->quiet, "No progress line on stderr");
  app.add_option("--stats", o->stats, "Write statistics as JSON to this file");
  return [o] { return Run(*o); };
}

}  // namespace gimbal::cli
