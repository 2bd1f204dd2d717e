// `gimbal info SCENE [--json]`: what a scene holds and how long it took to load.
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "gimbal/io/load_scene.hpp"

namespace gimbal::cli {
// Named after the file: the command line builds as one unity source.
namespace info_command {
namespace {

struct Options {
  std::string scene;
  bool json = false;
  int patchLevel = Quake3Options{}.patchLevel;
};

nlohmann::json ToJson(const point3& p) { return {p.x, p.y, p.z}; }

nlohmann::json Describe(const Scene& s, const SceneLoadReport& r, const std::string& spec) {
  size_t texturesResolved = 0, texturesMissing = 0;
  if (r.quake3) {
    texturesResolved = r.quake3->texturesResolved;
    texturesMissing = r.quake3->texturesMissing;
  } else if (r.mesh) {
    texturesResolved = r.mesh->texturesResolved;
    texturesMissing = r.mesh->texturesMissing;
  }
  const aabb3 b = s.Bounds();
  nlohmann::json j = {
      {"scene", spec},
      {"format", r.format},
      {"vertices", s.VertexCount()},
      {"triangles", s.TriangleCount()},
      {"meshes", s.meshes.size()},
      {"instances", s.instances.size()},
      {"materials", s.materials.size()},
      {"textures", s.textures.size()},
      {"textures_resolved", texturesResolved},
      {"textures_missing", texturesMissing},
      {"lights", s.lights.size()},
      {"cameras", s.cameras.size()},
      {"entities", s.entities.size()},
      {"bounds", {{"min", ToJson(b.min)}, {"max", ToJson(b.max)}}},
      {"load_ms", r.seconds * 1000.0},
  };
  if (r.quake3) {
    const Quake3Stats& q = *r.quake3;
    j["quake3"] = {{"faces",
                    {{"polygon", q.polygonFaces},
                     {"mesh", q.meshFaces},
                     {"patch", q.patchFaces},
                     {"billboard", q.billboardFaces},
                     {"other", q.otherFaces}}},
                   {"patch_triangles", q.patchTriangles},
                   {"surfaces",
                    {{"opaque", q.opaqueFaces},
                     {"blended", q.blendedFaces},
                     {"sky", q.skyFaces},
                     {"nodraw", q.nodrawFaces}}},
                   {"shader_scripts", q.shaderScripts},
                   {"shaders_parsed", q.shadersParsed},
                   {"textures_by_shader", q.texturesByShader},
                   {"shader_images_missing", q.shaderImagesMissing},
                   {"shader_warnings", q.shaderWarnings},
                   {"entities_by_class", q.entitiesByClass}};
  }
  return j;
}

void PrintText(const nlohmann::json& j) {
  std::printf("scene      %s (%s)\n", j["scene"].get<std::string>().c_str(),
              j["format"].get<std::string>().c_str());
  for (const char* key : {"vertices", "triangles", "meshes", "instances", "materials", "textures",
                          "textures_resolved", "textures_missing", "lights", "cameras", "entities"})
    std::printf("%-18s %zu\n", key, j[key].get<size_t>());
  const auto& b = j["bounds"];
  std::printf("%-18s (%g, %g, %g) .. (%g, %g, %g)\n", "bounds", b["min"][0].get<double>(),
              b["min"][1].get<double>(), b["min"][2].get<double>(), b["max"][0].get<double>(),
              b["max"][1].get<double>(), b["max"][2].get<double>());
  std::printf("%-18s %.1f ms\n", "load time", j["load_ms"].get<double>());
  if (j.contains("quake3")) {
    const auto& q = j["quake3"];
    const auto& f = q["faces"];
    std::printf("faces              %zu polygon, %zu mesh, %zu patch, %zu billboard, %zu other\n",
                f["polygon"].get<size_t>(), f["mesh"].get<size_t>(), f["patch"].get<size_t>(),
                f["billboard"].get<size_t>(), f["other"].get<size_t>());
    std::printf("patch triangles    %zu\n", q["patch_triangles"].get<size_t>());
    const auto& k = q["surfaces"];
    std::printf("surfaces           %zu opaque, %zu blended, %zu sky, %zu nodraw\n",
                k["opaque"].get<size_t>(), k["blended"].get<size_t>(), k["sky"].get<size_t>(),
                k["nodraw"].get<size_t>());
    std::printf(
        "shaders            %zu parsed from %zu scripts; %zu of the textures are shaders, "
        "%zu of those lack their image\n",
        q["shaders_parsed"].get<size_t>(), q["shader_scripts"].get<size_t>(),
        q["textures_by_shader"].get<size_t>(), q["shader_images_missing"].get<size_t>());
    std::printf("shader warnings    %zu\n", q["shader_warnings"].size());
    for (const auto& w : q["shader_warnings"]) std::printf("  %s\n", w.get<std::string>().c_str());
    std::printf("entities by class\n");
    for (const auto& [name, count] : q["entities_by_class"].items())
      std::printf("  %-32s %zu\n", name.c_str(), count.get<size_t>());
  }
}

int Run(const Options& o) {
  SceneLoadOptions load;
  load.quake3.patchLevel = o.patchLevel;
  SceneLoadReport report;
  const Scene scene = LoadScene(o.scene, load, &report);
  const nlohmann::json j = Describe(scene, report, o.scene);
  if (o.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    PrintText(j);
  }
  return 0;
}

}  // namespace
}  // namespace info_command

Action SetupInfo(CLI::App& app) {
  using namespace info_command;
  auto options = std::make_shared<Options>();
  app.add_option("scene", options->scene,
                 "builtin:NAME, scene.json, a mesh file (.obj .ply .3ds .gltf ...), level.bsp or "
                 "pak.pk3:maps/level.bsp")
      ->required();
  app.add_flag("--json", options->json, "Print JSON instead of text");
  app.add_option("--patch-level", options->patchLevel,
                 "Quake III patch tessellation per 3x3 piece (1..64)")
      ->capture_default_str()
      ->check(IntegerIn(1, 64));
  return [options] { return Run(*options); };
}

}  // namespace gimbal::cli
