// `gimbal csg A union|difference|intersection B -o OUT.obj|OUT.ply`: constructive solid geometry
// on two closed solids, each any scene form (every instance's world-space triangles make the
// operand), written as one mesh.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "gimbal/bsp/csg.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/io/mesh_file.hpp"

namespace gimbal::cli {
// Named after the file: the command line builds as one unity source.
namespace csg_command {
namespace {

static_assert(int(CsgOperation::Union) == 0 && int(CsgOperation::Difference) == 1 &&
              int(CsgOperation::Intersection) == 2);

struct Options {
  std::string a, b, out;
  CsgOperation op = CsgOperation::Union;
};

std::string Lower(std::string s) {
  for (char& c : s) c = char(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return s;
}

int Run(const Options& o) {
  const std::string ext = Lower(std::filesystem::path(o.out).extension().string());
  if (ext != ".obj" && ext != ".ply") throw Failure("-o: '" + o.out + "' must end in .obj or .ply");
  SceneLoadOptions load;
  load.quake3.loadTextures = false;
  load.mesh.generateNormals = false;
  const Scene a = LoadScene(o.a, load);
  const Scene b = LoadScene(o.b, load);
  CsgStats stats;
  Mesh mesh;
  try {
    mesh = Csg(a.WorldTriangles(), b.WorldTriangles(), o.op, &stats);
  } catch (const std::invalid_argument& e) {
    // "A: what" -> "A (file): what"
    const std::string what = e.what();
    const bool isB = what.rfind("B: ", 0) == 0;
    if (what.rfind("A: ", 0) != 0 && !isB) throw;
    throw Failure(what.substr(0, 1) + " (" + (isB ? o.b : o.a) + "): " + what.substr(3));
  }
  WriteMeshFile(o.out, mesh);
  std::printf("%s: %s, %zu vertices, %zu triangles, %s, %.1f ms\n", o.out.c_str(), ToString(o.op),
              mesh.positions.size(), mesh.TriangleCount(), stats.closed ? "closed" : "NOT closed",
              stats.ms);
  if (!stats.closed)
    std::fprintf(stderr, "gimbal: warning: the result has edges not shared by two triangles\n");
  return 0;
}

}  // namespace
}  // namespace csg_command

Action SetupCsg(CLI::App& app) {
  using namespace csg_command;
  auto o = std::make_shared<Options>();
  const char* form = "builtin:NAME, scene.json or a mesh file: a closed solid";
  app.add_option("a", o->a, std::string("The first solid: ") + form)->required();
  app.add_option("operation", o->op, "union, difference (A minus B) or intersection")
      ->required()
      ->transform(Choice({"union", "difference", "intersection"}));  // CsgOperation's order
  app.add_option("b", o->b, std::string("The second solid: ") + form)->required();
  app.add_option("-o,--out", o->out, "The result: OUT.obj or OUT.ply")->required();
  return [o] { return Run(*o); };
}

}  // namespace gimbal::cli
