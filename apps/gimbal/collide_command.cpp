// `gimbal collide SCENE --radius R --moves FILE [--slide] [--world brushes|all] [--out FILE]`:
// swept spheres (or, with --slide, the slide move) through a Quake III level's brushes or,
// for any other scene (a mesh, a scene file, builtin:NAME), through the polygon BSP of its world
// triangles; one JSON object a line for each move of FILE (`x0 y0 z0 x1 y1 z1` a line, in the
// world frame of `gimbal info` and `gimbal render`).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/collide/brush_trace.hpp"
#include "gimbal/collide/mesh_trace.hpp"
#include "gimbal/io/load_scene.hpp"

namespace gimbal::cli {
// Named after the file: the command line builds as one unity source.
namespace collide_command {
namespace {

constexpr int kSlideSteps = 60;  // one second in steps of 1/60 s
static_assert(int(CollideWorld::Brushes) == 0 && int(CollideWorld::All) == 1);

struct Options {
  std::string scene, moves, out;
  float radius = 0.0f;
  bool slide = false;
  CollideWorld world = CollideWorld::All;
  int patchLevel = Quake3Options{}.patchLevel;
};

struct Move {
  point3 from, to;
};

std::vector<Move> ReadMoves(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Failure(path + ": cannot open the moves file");
  std::vector<Move> moves;
  std::string line;
  for (size_t number = 1; std::getline(in, line); ++number) {
    std::istringstream words(line);
    std::vector<std::string> parts;
    for (std::string w; words >> w;) parts.push_back(w);
    if (parts.empty()) continue;  // blank lines are allowed
    float v[6];
    bool ok = parts.size() == 6;
    for (size_t i = 0; ok && i < 6; ++i) {
      const std::optional<double> d = ParseNumber(parts[i]);
      v[i] = d ? static_cast<float>(*d) : 0.0f;
      ok = d && std::isfinite(v[i]);
    }
    if (!ok)
      throw Failure(path + ": line " + std::to_string(number) +
                    ": expected six finite numbers x0 y0 z0 x1 y1 z1, got '" + line + "'");
    moves.push_back({{v[0], v[1], v[2]}, {v[3], v[4], v[5]}});
  }
  if (in.bad()) throw Failure(path + ": cannot read the moves file");
  return moves;
}

// Floats as the shortest text that reads back as the same float.
std::string Num(float f) {
  char buf[32];
  for (int digits = 6; digits <= 9; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, static_cast<double>(f));
    if (std::strtof(buf, nullptr) == f) break;
  }
  return buf;
}
std::string Vec(const point3& p) {
  return "[" + Num(p.x) + ", " + Num(p.y) + ", " + Num(p.z) + "]";
}

int Run(const Options& o) {
  if (!std::isfinite(o.radius)) throw Failure("--radius: too large for a float");
  SceneLoadOptions load;
  load.quake3.patchLevel = o.patchLevel;
  load.quake3.loadTextures = false;
  SceneLoadReport report;
  const Scene scene = LoadScene(o.scene, load, &report);
  const std::vector<Move> moves = ReadMoves(o.moves);
  // A level collides with its brushes (and patches); anything else with its triangles, through
  // their polygon BSP: solid inside when the mesh is closed, a surface only when it is not.
  std::unique_ptr<SphereTracer> tracer;
  if (report.format == "quake3") {
    tracer = std::make_unique<BrushTracer>(scene, o.world);
  } else {
    tracer = std::make_unique<MeshTracer>(BspTree::Build(scene));
  }

  std::FILE* out = stdout;
  if (!o.out.empty()) {
    out = std::fopen(o.out.c_str(), "w");
    if (!out) throw Failure(o.out + ": cannot open for writing");
  }
  for (const Move& m : moves) {
    std::string line;
    if (!o.slide) {
      const SweepHit h = tracer->Sweep(m.from, m.to, o.radius);
      line = "{\"fraction\": " + Num(h.fraction) + ", \"point\": " + Vec(h.point) +
             ", \"normal\": " + Vec(h.normal) +
             ", \"start_solid\": " + (h.startSolid ? "true" : "false") + "}";
    } else {
      // The move is a velocity per second; the clipped velocity carries from step to step.
      point3 p = m.from, v = m.to - m.from;
      std::vector<point3> path = {p};
      size_t bumps = 0;
      for (int step = 0; step < kSlideSteps; ++step) {
        const SlideStep s = SlideMove(*tracer, p, v, o.radius, 1.0f / kSlideSteps);
        if (s.startSolid) break;
        path.insert(path.end(), s.hits.begin(), s.hits.end());
        bumps += s.hits.size();
        p = s.end;
        v = s.velocity;
      }
      path.push_back(p);
      line = "{\"end\": " + Vec(p) + ", \"path\": [";
      for (size_t i = 0; i < path.size(); ++i) line += (i ? ", " : "") + Vec(path[i]);
      line += "], \"bumps\": " + std::to_string(bumps) + "}";
    }
    std::fprintf(out, "%s\n", line.c_str());
  }
  const bool failed = std::ferror(out) != 0;
  if (out != stdout) {
    if (std::fclose(out) != 0 || failed) throw Failure(o.out + ": cannot write");
  } else if (failed || std::fflush(out) != 0) {
    throw Failure("cannot write the output");
  }
  return 0;
}

}  // namespace
}  // namespace collide_command

Action SetupCollide(CLI::App& app) {
  using namespace collide_command;
  auto o = std::make_shared<Options>();
  app.add_option("scene", o->scene,
                 "A Quake III level (level.bsp or pak.pk3:maps/level.bsp): its solid brushes; or "
                 "any other scene (a mesh, a scene file, builtin:NAME): the polygon BSP of its "
                 "triangles, whose inside is solid when the mesh is closed (every edge shared by "
                 "two triangles); an open mesh is a surface only, and start_solid then comes "
                 "only from the sphere overlapping it")
      ->required();
  app.add_option("--radius", o->radius, "The sphere's radius (0: a ray)")
      ->required()
      ->check(NonNegative());
  app.add_option("--moves", o->moves,
                 "File of moves, one a line: x0 y0 z0 x1 y1 z1 in the world frame (with --slide: "
                 "a start and a velocity per second, (x1 - x0, y1 - y0, z1 - z0))")
      ->required();
  app.add_flag("--slide", o->slide,
               "Slide for one second in steps of 1/60 s instead of sweeping to the first contact");
  app.add_option(
         "--world", o->world,
         "brushes (the world's solid brushes) or all (with patches); a Quake III level's only")
      ->transform(Choice({"brushes", "all"}))  // CollideWorld's order
      ->default_str("all");
  app.add_option("--patch-level", o->patchLevel, "Quake III patch tessellation (1..64)")
      ->capture_default_str()
      ->check(IntegerIn(1, 64));
  app.add_option("--out", o->out, "Write the JSON lines to this file (default: standard output)");
  return [o] { return Run(*o); };
}

}  // namespace gimbal::cli
