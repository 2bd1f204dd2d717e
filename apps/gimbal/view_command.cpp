// `gimbal view SCENE`: a window (SDL2) to fly and walk through a scene, drawn each frame by the
// rasterizer into a streaming texture. The input, the camera and the movement are the view
// module's (gimbal/view/), so that a recorded run replays exactly and is tested without a
// window; this file is the window around them.
#include <SDL.h>
#include <SDL_ttf.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/collide/brush_trace.hpp"
#include "gimbal/collide/mesh_trace.hpp"
#include "gimbal/io/image.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/raster/renderer.hpp"
#include "gimbal/view/controller.hpp"
#include "gimbal/view/input.hpp"

namespace gimbal::cli {
// Named after the file: the command line builds as one unity source.
namespace view_command {
namespace {

constexpr float kDegreesToRadians = std::numbers::pi_v<float> / 180.0f;
const char* const kFont = "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf";
const char* const kShadingNames[] = {"flat", "gouraud", "phong", "depth", "normals"};
const char* const kCullNames[] = {"none", "cw", "ccw"};

struct ViewOptions {
  std::string scene, record, replay, stats, screenshot;
  std::vector<int> size = {1280, 720};
  bool fullscreen = false;
  int vsync = 1;  // off, on
  float fov = 0.0f;
  int threads = 0, frames = 0, patchLevel = Quake3Options{}.patchLevel;
  int shading = int(Shading::Gouraud);
  float overbright = Quake3Options{}.overbright;
  bool noTextures = false;
};

// What the user toggles, applied to the scene the renderer draws and its options.
struct Toggles {
  Shading shading = Shading::Gouraud;
  CullMode cull = CullMode::CCW;
  bool textures = true, lightmaps = true, help = false;
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double at = p * double(v.size() - 1);
  const size_t i = size_t(at);
  const double f = at - double(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

// The scene as drawn: materials with their textures or lightmaps taken away when toggled off.
void ApplyTextureToggles(const Scene& original, const Toggles& t, Scene& drawn) {
  for (size_t m = 0; m < drawn.materials.size(); ++m) {
    drawn.materials[m].diffuseTexture = t.textures ? original.materials[m].diffuseTexture : -1;
    drawn.materials[m].lightmap = t.lightmaps ? original.materials[m].lightmap : -1;
  }
}

// The headlight `gimbal render` uses when the scene has no lights: white, along the view.
std::vector<Light> Lights(const Scene& scene, const Camera& camera) {
  if (!scene.lights.empty()) return scene.lights;
  Light l;
  l.direction = (camera.target - camera.eye).Normalized();
  return {l};
}

// SDL's key presses as the view module's actions.
std::optional<ViewAction> ActionOf(SDL_Keycode key) {
  switch (key) {
    case SDLK_1:
      return ViewAction::ShadeFlat;
    case SDLK_2:
      return ViewAction::ShadeGouraud;
    case SDLK_3:
      return ViewAction::ShadePhong;
    case SDLK_4:
      return ViewAction::ShadeDepth;
    case SDLK_5:
      return ViewAction::ShadeNormals;
    case SDLK_t:
      return ViewAction::ToggleTextures;
    case SDLK_l:
      return ViewAction::ToggleLightmaps;
    case SDLK_b:
      return ViewAction::CycleCull;
    case SDLK_f:
      return ViewAction::ToggleWalk;
    case SDLK_F12:
      return ViewAction::Screenshot;
    case SDLK_h:
      return ViewAction::ToggleHelp;
    case SDLK_ESCAPE:
      return ViewAction::Quit;
    default:
      return std::nullopt;
  }
}

uint32_t HeldKeys() {
  const Uint8* k = SDL_GetKeyboardState(nullptr);
  uint32_t held = 0;
  if (k[SDL_SCANCODE_W]) held |= kKeyForward;
  if (k[SDL_SCANCODE_A]) held |= kKeyLeft;
  if (k[SDL_SCANCODE_S]) held |= kKeyBack;
  if (k[SDL_SCANCODE_D]) held |= kKeyRight;
  if (k[SDL_SCANCODE_SPACE]) held |= kKeyUp;
  if (k[SDL_SCANCODE_C]) held |= kKeyDown;
  if (k[SDL_SCANCODE_LSHIFT] || k[SDL_SCANCODE_RSHIFT]) held |= kKeyFast;
  return held;
}

// SDL's resources, released in reverse order however the run ends.
struct Sdl {
  SDL_Window* window = nullptr;
  SDL_Renderer* renderer = nullptr;
  SDL_Texture* frame = nullptr;
  TTF_Font* font = nullptr;
  bool ttf = false;
  ~Sdl() {
    if (font) TTF_CloseFont(font);
    if (ttf) TTF_Quit();
    if (frame) SDL_DestroyTexture(frame);
    if (renderer) SDL_DestroyRenderer(renderer);
    if (window) SDL_DestroyWindow(window);
    SDL_Quit();
  }
};

// Draws lines of text at the top left over a dark box.
void DrawOverlay(Sdl& sdl, const std::vector<std::string>& lines) {
  if (!sdl.font || lines.empty()) return;
  int y = 4;
  for (const std::string& line : lines) {
    SDL_Surface* s = TTF_RenderUTF8_Blended(sdl.font, line.c_str(), SDL_Color{255, 255, 255, 255});
    if (!s) continue;
    SDL_Texture* t = SDL_CreateTextureFromSurface(sdl.renderer, s);
    const SDL_Rect box{4, y, s->w + 8, s->h};
    const SDL_Rect at{8, y, s->w, s->h};
    SDL_SetRenderDrawBlendMode(sdl.renderer, SDL_BLENDMODE_BLEND);
    SDL_SetRenderDrawColor(sdl.renderer, 0, 0, 0, 160);
    SDL_RenderFillRect(sdl.renderer, &box);
    if (t) SDL_RenderCopy(sdl.renderer, t, nullptr, &at);
    if (t) SDL_DestroyTexture(t);
    y += s->h;
    SDL_FreeSurface(s);
  }
}

std::string Format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

nlohmann::json Triple(const point3& p) { return {p.x, p.y, p.z}; }

std::string RendererName(SDL_Renderer* r) {
  SDL_RendererInfo info;
  return r && SDL_GetRendererInfo(r, &info) == 0 && info.name ? info.name : "";
}

int Run(const ViewOptions& o) {
  // Everything that can fail on bad input happens before a window opens.
  std::vector<InputFrame> replay;
  if (!o.replay.empty()) replay = ReadInputRecording(o.replay);
  SceneLoadOptions load;
  load.quake3.patchLevel = o.patchLevel;
  load.quake3.overbright = o.overbright;
  // The game's brightness, as gimbal render draws a level by default (quake3.hpp): unlit
  // surfaces at 1/2^B, the frame through the gamma ramp.
  constexpr int kOverbrightBits = 1;
  constexpr float kGamma = 1.0f;
  load.quake3.identityLight = 1.0f / float(1 << kOverbrightBits);
  load.quake3.loadTextures = !o.noTextures;
  SceneLoadReport report;
  const Scene scene = LoadScene(o.scene, load, &report);
  std::ofstream record;
  if (!o.record.empty()) {
    record.open(o.record, std::ios::binary);
    if (!record) throw Failure(o.record + ": cannot write the input recording");
    record << kInputHeader << "\n# seconds held mouse_dx mouse_dy wheel [action ...]\n";
  }
  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((!display || !*display) && (!wayland || !*wayland))
    throw Failure("gimbal view needs a display: DISPLAY and WAYLAND_DISPLAY are unset");

  int width = o.size[0], height = o.size[1];
  // The camera `gimbal render` starts from; a mesh's framing camera gets planes for flying
  // into it (the framing planes hug the scene's box).
  Camera start = !scene.cameras.empty()
                     ? scene.cameras.front()
                     : FramingCamera(scene, 60.0f * kDegreesToRadians, width, height);
  if (scene.cameras.empty()) {
    const aabb3 b = scene.Bounds();
    const float size = b.IsEmpty() ? 1.0f : std::max((b.max - b.min).Mag(), 1e-6f);
    start.zNear = size * 1e-3f;
    start.zFar = size * 20.0f;
  }
  if (o.fov != 0.0f) start.fovX = o.fov * kDegreesToRadians;
  const MoveSettings settings = MoveSettings::ForScene(scene);
  CameraController camera(start, settings);

  // Collision for walking: a level's brushes, else the scene's polygon BSP (built the first
  // time walking is asked for).
  std::unique_ptr<SphereTracer> world;
  if (!scene.collision.Empty()) world = std::make_unique<BrushTracer>(scene);

  Sdl sdl;
  if (SDL_Init(SDL_INIT_VIDEO) != 0)
    throw Failure(std::string("cannot open a window: ") + SDL_GetError());
  Uint32 flags = SDL_WINDOW_RESIZABLE;
  if (o.fullscreen) flags |= SDL_WINDOW_FULLSCREEN_DESKTOP;
  const std::string title = "gimbal view: " + o.scene;
  sdl.window = SDL_CreateWindow(title.c_str(), SDL_WINDOWPOS_UNDEFINED, SDL_WINDOWPOS_UNDEFINED,
                                width, height, flags);
  if (!sdl.window) throw Failure(std::string("cannot open a window: ") + SDL_GetError());
  sdl.renderer = SDL_CreateRenderer(sdl.window, -1, o.vsync ? SDL_RENDERER_PRESENTVSYNC : 0);
  if (!sdl.renderer) throw Failure(std::string("cannot draw in the window: ") + SDL_GetError());
  if (o.fullscreen) SDL_GetWindowSize(sdl.window, &width, &height);
  if (TTF_Init() == 0) {
    sdl.ttf = true;
    sdl.font = TTF_OpenFont(kFont, 15);
  }
  if (!sdl.font) std::fprintf(stderr, "gimbal view: no overlay: cannot open %s\n", kFont);
  const bool live = replay.empty();
  if (live) SDL_SetRelativeMouseMode(SDL_TRUE);  // may fail (no pointer grab): look still works

  Toggles toggles;
  toggles.shading = Shading(o.shading);
  toggles.textures = toggles.lightmaps = !o.noTextures;
  Scene drawn = scene;
  std::unique_ptr<Renderer> renderer;
  Image image;
  std::vector<double> frameMs, drawMs, presentMs;
  std::string message;
  RenderStats stats;
  size_t framesInSolid = 0;
  int screenshots = 0;
  bool quit = false;
  auto last = std::chrono::steady_clock::now();
  for (int frameIndex = 0; !quit; ++frameIndex) {
    if (o.frames > 0 && frameIndex >= o.frames) break;
    if (!live && size_t(frameIndex) >= replay.size()) break;
    const auto t0 = std::chrono::steady_clock::now();

    // The frame's input: from SDL, or from the recording (SDL's events are still drained, and
    // a window closed ends the run).
    InputFrame in;
    SDL_Event e;
    while (SDL_PollEvent(&e)) {
      if (e.type == SDL_QUIT) quit = true;
      if (!live) continue;
      if (e.type == SDL_MOUSEMOTION) {
        in.mouseDx += e.motion.xrel;
        in.mouseDy += e.motion.yrel;
      } else if (e.type == SDL_MOUSEWHEEL) {
        in.wheel += e.wheel.y;
      } else if (e.type == SDL_KEYDOWN && !e.key.repeat) {
        if (const auto a = ActionOf(e.key.keysym.sym)) in.events.push_back({*a, 0, 0});
      } else if (e.type == SDL_WINDOWEVENT && e.window.event == SDL_WINDOWEVENT_SIZE_CHANGED) {
        in.events.push_back({ViewAction::Resize, std::clamp(e.window.data1, 1, 16384),
                             std::clamp(e.window.data2, 1, 16384)});
      }
    }
    if (live) {
      in.held = HeldKeys();
      const double dt = std::chrono::duration<double>(t0 - last).count();
      in.seconds = float(std::clamp(frameIndex == 0 ? 1.0 / 60.0 : dt, 1e-4, 0.25));
    } else {
      in = replay[size_t(frameIndex)];
    }
    last = t0;
    if (record.is_open()) record << FormatInputFrame(in) << "\n";

    bool texturesChanged = false, screenshot = false;
    for (const InputEvent& ev : in.events) {
      switch (ev.action) {
        case ViewAction::ShadeFlat:
          toggles.shading = Shading::Flat;
          break;
        case ViewAction::ShadeGouraud:
          toggles.shading = Shading::Gouraud;
          break;
        case ViewAction::ShadePhong:
          toggles.shading = Shading::Phong;
          break;
        case ViewAction::ShadeDepth:
          toggles.shading = Shading::Depth;
          break;
        case ViewAction::ShadeNormals:
          toggles.shading = Shading::Normals;
          break;
        case ViewAction::ToggleTextures:
          toggles.textures = !toggles.textures;
          texturesChanged = true;
          break;
        case ViewAction::ToggleLightmaps:
          toggles.lightmaps = !toggles.lightmaps;
          texturesChanged = true;
          break;
        case ViewAction::CycleCull:
          toggles.cull = CullMode((int(toggles.cull) + 1) % 3);
          break;
        case ViewAction::ToggleWalk:
          if (!camera.Walking() && !world) {
            world = std::make_unique<MeshTracer>(BspTree::Build(scene));
          }
          if (camera.Walking()) {
            camera.SetWalking(false, nullptr);
            message = "flying";
          } else {
            message =
                camera.SetWalking(true, world.get()) ? "walking" : "cannot walk here: inside solid";
          }
          break;
        case ViewAction::Screenshot:
          screenshot = true;
          break;
        case ViewAction::ToggleHelp:
          toggles.help = !toggles.help;
          break;
        case ViewAction::Trace:
          break;  // not bound: the window draws with the rasterizer only
        case ViewAction::Quit:
          quit = true;
          break;
        case ViewAction::Resize:
          width = ev.width;
          height = ev.height;
          if (!live) SDL_SetWindowSize(sdl.window, width, height);
          break;
      }
    }
    if (texturesChanged) ApplyTextureToggles(scene, toggles, drawn);

    camera.Step(in, world.get());
    if (camera.Walking()) {
      const point3 c = camera.BodyCentre();
      framesInSolid += world->Sweep(c, c, settings.radius).startSolid;
    }

    // Draw: the renderer is rebuilt when the size or the options change (its buffers are
    // reused from frame to frame otherwise).
    RenderOptions ro;
    ro.width = width;
    ro.height = height;
    ro.shading = toggles.shading;
    ro.cull = toggles.cull;
    ro.threads = o.threads;
    ro.textures = toggles.textures || toggles.lightmaps;
    if (!renderer || renderer->Options().width != width || renderer->Options().height != height ||
        renderer->Options().shading != ro.shading || renderer->Options().cull != ro.cull ||
        renderer->Options().textures != ro.textures)
      renderer = std::make_unique<Renderer>(ro);
    const Camera& cam = camera.Current();
    const View view = MakeView(cam, width, height);
    const auto drawStart = std::chrono::steady_clock::now();
    renderer->Render(drawn, view, Lights(scene, cam), scene.ambient, image, nullptr, &stats);
    if (report.quake3) ApplyGammaRamp(image, kGamma, kOverbrightBits);
    const auto drawEnd = std::chrono::steady_clock::now();
    drawMs.push_back(std::chrono::duration<double, std::milli>(drawEnd - drawStart).count());

    int tw = 0, th = 0;
    if (sdl.frame) SDL_QueryTexture(sdl.frame, nullptr, nullptr, &tw, &th);
    if (!sdl.frame || tw != width || th != height) {
      if (sdl.frame) SDL_DestroyTexture(sdl.frame);
      // Bytes R, G, B, A in memory: SDL's ABGR8888 on little-endian x86.
      sdl.frame = SDL_CreateTexture(sdl.renderer, SDL_PIXELFORMAT_ABGR8888,
                                    SDL_TEXTUREACCESS_STREAMING, width, height);
      if (!sdl.frame)
        throw Failure(std::string("cannot make the frame texture: ") + SDL_GetError());
    }
    SDL_UpdateTexture(sdl.frame, nullptr, image.pixels.data(), width * 4);
    SDL_RenderClear(sdl.renderer);
    SDL_RenderCopy(sdl.renderer, sdl.frame, nullptr, nullptr);
    const double lastMs = frameMs.empty() ? 0.0 : frameMs.back();
    std::vector<std::string> overlay = {
        Format("%.2f ms  %.0f fps", lastMs, lastMs > 0.0 ? 1000.0 / lastMs : 0.0),
        Format("%.0f triangles drawn", double(stats.trianglesDrawn)),
        Format("at %.1f, %.1f, %.1f", cam.eye.x, cam.eye.y, cam.eye.z),
        std::string(camera.Walking() ? "walking" : "flying") + ", " +
            kShadingNames[int(toggles.shading)] + ", cull " + kCullNames[int(toggles.cull)] +
            (toggles.textures ? "" : ", no textures") +
            (toggles.lightmaps ? "" : ", no lightmaps") + "  (H: help)"};
    if (!message.empty()) overlay.push_back(message);
    if (toggles.help)
      for (const char* line :
           {"mouse: look   W A S D: move   Space, C: up, down (walking: Space jumps)",
            "Shift: faster   wheel: speed   F: walk or fly",
            "1-5: flat, Gouraud, Phong, depth, normals   T: textures   L: lightmaps",
            "B: cull mode   F12: screenshot   H: this help   Esc: quit"})
        overlay.emplace_back(line);
    DrawOverlay(sdl, overlay);
    SDL_RenderPresent(sdl.renderer);
    presentMs.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - drawEnd)
            .count());
    if (screenshot) {
      const std::string path = "gimbal-view-" + std::to_string(++screenshots) + ".png";
      WritePng(path, image);
      message = "saved " + path;
    }
    frameMs.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }

  if (!o.screenshot.empty() && !image.pixels.empty()) WritePng(o.screenshot, image);
  const Camera& cam = camera.Current();
  const double median = Percentile(frameMs, 0.5);
  std::printf("gimbal view: %zu frames at %dx%d, frame %.2f ms median, %.2f ms p99\n",
              frameMs.size(), width, height, median, Percentile(frameMs, 0.99));
  if (!o.stats.empty()) {
    const nlohmann::json j = {
        {"scene", o.scene},
        {"frames", frameMs.size()},
        {"frame_ms_median", median},
        {"frame_ms_p99", Percentile(frameMs, 0.99)},
        {"fps_median", median > 0.0 ? 1000.0 / median : 0.0},
        // Parts of a frame: the rasterizer's Render, and the upload, overlay and present.
        {"render_ms_median", Percentile(drawMs, 0.5)},
        {"present_ms_median", Percentile(presentMs, 0.5)},
        {"width", width},
        {"height", height},
        {"threads", renderer ? renderer->ThreadCount() : 0},
        {"sdl_renderer", RendererName(sdl.renderer)},
        {"final_position", Triple(camera.Walking() ? camera.BodyCentre() : cam.eye)},
        {"walking", camera.Walking()},
        {"frames_in_solid", framesInSolid},
        {"shading", kShadingNames[int(toggles.shading)]},
        // The camera of the last frame, for `gimbal render --eye --at --up --fov --near --far`.
        {"camera",
         {{"eye", Triple(cam.eye)},
          {"target", Triple(cam.target)},
          {"up", Triple(cam.up)},
          {"fov_degrees", cam.fovX / kDegreesToRadians},
          {"near", cam.zNear},
          {"far", cam.zFar}}},
    };
    std::ofstream file(o.stats);
    file << j.dump(2) << "\n";
    if (!file) throw Failure(o.stats + ": cannot write the statistics");
  }
  return 0;
}

}  // namespace
}  // namespace view_command

Action SetupView(CLI::App& app) {
  using namespace view_command;
  auto o = std::make_shared<ViewOptions>();
  app.add_option("scene", o->scene,
                 "builtin:NAME, scene.json, a mesh file, level.bsp or pak.pk3:maps/level.bsp")
      ->required();
  AddSizeOption(app, "--size", o->size, 16384, "Window size");
  app.add_flag("--fullscreen", o->fullscreen, "Fill the screen");
  app.add_option("--vsync", o->vsync, "Wait for the display's refresh: on or off")
      ->transform(Choice({"off", "on"}))
      ->default_str("on");
  app.add_option("--fov", o->fov, "Horizontal field of view in degrees")
      ->check(OpenRange(0.0, 180.0));
  app.add_option("--shading", o->shading, "flat, gouraud, phong, depth or normals at the start")
      ->transform(Choice({"flat", "gouraud", "phong", "depth", "normals"}))
      ->default_str("gouraud");
  app.add_option("--threads", o->threads, "Threads (0: the cores this process may run on)")
      ->capture_default_str()
      ->check(IntegerIn(0, 1024));
  app.add_option("--record", o->record, "Write every frame's input to this file");
  app.add_option("--replay", o->replay, "Play back a recording, with its time steps");
  app.add_option("--frames", o->frames, "Stop after N frames (0: when closed, or the replay ends)")
      ->check(IntegerIn(0, 100000000));
  app.add_option("--stats", o->stats,
                 "Write frames, frame_ms_median, frame_ms_p99, fps_median, width, height, "
                 "final_position and the last camera as JSON");
  app.add_option("--screenshot", o->screenshot, "Save the last frame as PNG");
  app.add_option("--patch-level", o->patchLevel, "Quake III patch tessellation (1..64)")
      ->capture_default_str()
      ->check(IntegerIn(1, 64));
  app.add_option("--overbright", o->overbright, "Quake III lightmap factor")
      ->capture_default_str()
      ->check(NonNegative());
  app.add_flag("--no-textures", o->noTextures, "Draw without textures and lightmaps");
  return [o] { return Run(*o); };
}

}  // namespace gimbal::cli
