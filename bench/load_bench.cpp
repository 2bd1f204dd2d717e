// bench/load: loading real data. gimbal's Quake III reader against Assimp's own Q3BSP importer
// on the biggest map of openarena-081-maps (ctf_inyard, 5,348 faces), both from a .pk3; gimbal
// also tessellates the patches and, in the first case, resolves and decodes the textures and
// builds their mip chains, which Assimp does not. Then the Stanford bunny (bunny.obj).
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <benchmark/benchmark.h>

#include <assimp/Importer.hpp>
#include <cstdio>
#include <filesystem>
#include <string>

#include <zip.h>

#include "bench_util.hpp"
#include "gimbal/io/mesh_file.hpp"
#include "gimbal/io/quake3.hpp"

namespace {

const std::string kBase = GIMBAL_DATA_DIR "/usr/share/games/openarena/baseoa/";
const std::string kPk3 = kBase + "pak1-maps.pk3";
const std::string kLevel = kPk3 + ":maps/ctf_inyard.bsp";
const std::string kBunny = GIMBAL_DATA_DIR "/usr/share/glmark2/models/bunny.obj";
// Assimp's Q3BSP importer reads the first map of an archive: give it one holding only
// ctf_inyard, so both sides do the same work.
const std::string kSinglePk3 =
    (std::filesystem::temp_directory_path() / "gimbal-bench-ctf_inyard.pk3").string();

bool WriteSingleMapPk3() {
  int error = 0;
  zip_t* in = zip_open(kPk3.c_str(), ZIP_RDONLY, &error);
  if (!in) return false;
  zip_stat_t st;
  zip_stat_init(&st);
  bool ok = zip_stat(in, "maps/ctf_inyard.bsp", 0, &st) == 0;
  std::string bytes(ok ? size_t(st.size) : 0, '\0');
  if (ok) {
    zip_file_t* f = zip_fopen(in, "maps/ctf_inyard.bsp", 0);
    ok = f && zip_fread(f, bytes.data(), st.size) == zip_int64_t(st.size);
    if (f) zip_fclose(f);
  }
  zip_discard(in);
  if (!ok) return false;
  std::filesystem::remove(kSinglePk3);
  zip_t* out = zip_open(kSinglePk3.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &error);
  if (!out) return false;
  zip_source_t* src = zip_source_buffer(out, bytes.data(), bytes.size(), 0);
  ok = src && zip_file_add(out, "maps/ctf_inyard.bsp", src, ZIP_FL_OVERWRITE) >= 0;
  return zip_close(out) == 0 && ok;
}

size_t AssimpTriangles(const aiScene* s) {
  size_t n = 0;
  for (unsigned i = 0; s && i < s->mNumMeshes; ++i) n += s->mMeshes[i]->mNumFaces;
  return n;
}

bool Validate() {
  if (!std::filesystem::exists(kPk3)) {
    std::fprintf(stderr, "validation: %s is missing (run scripts/fetch-data)\n", kPk3.c_str());
    return false;
  }
  if (!WriteSingleMapPk3()) {
    std::fprintf(stderr, "validation: cannot write %s\n", kSinglePk3.c_str());
    return false;
  }
  gimbal::Quake3Stats stats;
  const gimbal::Scene s = gimbal::LoadQuake3(kLevel, {}, &stats);
  // Counts verified independently (tests/io/quake3_test.cpp; the 55 names resolved through
  // images and shader scripts: tests/io/quake3_shader_level_test.cpp and its oracle).
  const bool gimbalOk = stats.polygonFaces == 4664 && stats.patchFaces == 212 &&
                        stats.texturesResolved == 55 && s.meshes.size() == 1;
  Assimp::Importer importer;
  const aiScene* a = importer.ReadFile(kSinglePk3, aiProcess_Triangulate);
  std::printf(
      "validation: ctf_inyard: gimbal %zu triangles (%zu from patches), %zu textures "
      "resolved; assimp %zu triangles\n",
      s.meshes.empty() ? size_t{0} : s.meshes[0].TriangleCount(), stats.patchTriangles,
      stats.texturesResolved, AssimpTriangles(a));
  // The bunny: 69,666 triangles (counted from the file's 'f' lines).
  const gimbal::Scene bunny = gimbal::LoadMeshFile(kBunny);
  Assimp::Importer bunnyImporter;
  const aiScene* b =
      bunnyImporter.ReadFile(kBunny, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  std::printf("validation: bunny: gimbal %zu triangles, assimp %zu\n",
              bunny.meshes.empty() ? size_t{0} : bunny.meshes[0].TriangleCount(),
              AssimpTriangles(b));
  return gimbalOk && a != nullptr && AssimpTriangles(a) > 0 && bunny.meshes.size() == 1 &&
         bunny.meshes[0].TriangleCount() == 69666 && AssimpTriangles(b) == 69666;
}

void LoadLevel_gimbal(benchmark::State& state) {
  size_t triangles = 0;
  for (auto _ : state) {
    const gimbal::Scene s = gimbal::LoadQuake3(kLevel);
    triangles = s.meshes[0].TriangleCount();
    benchmark::DoNotOptimize(triangles);
  }
  state.counters["triangles"] = double(triangles);
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(triangles));
}

void LoadLevelNoTextures_gimbal(benchmark::State& state) {
  gimbal::Quake3Options options;
  options.loadTextures = false;
  for (auto _ : state) {
    const gimbal::Scene s = gimbal::LoadQuake3(kLevel, options);
    benchmark::DoNotOptimize(s.meshes.data());
  }
}

void LoadLevel_assimp(benchmark::State& state) {
  for (auto _ : state) {
    Assimp::Importer importer;
    const aiScene* a = importer.ReadFile(kSinglePk3, aiProcess_Triangulate);
    benchmark::DoNotOptimize(a);
  }
}

// gimbal reads through Assimp, then converts the frame and builds crease-angle normals (the
// bunny has none); the peer is Assimp's read with the same triangulation and welding.
void LoadBunny_gimbal(benchmark::State& state) {
  for (auto _ : state) {
    const gimbal::Scene s = gimbal::LoadMeshFile(kBunny);
    benchmark::DoNotOptimize(s.meshes.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * 69666);
}

void LoadBunny_assimp(benchmark::State& state) {
  for (auto _ : state) {
    Assimp::Importer importer;
    const aiScene* b =
        importer.ReadFile(kBunny, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
    benchmark::DoNotOptimize(b);
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * 69666);
}

}  // namespace

BENCHMARK(LoadLevel_gimbal)->Unit(benchmark::kMillisecond);
BENCHMARK(LoadLevelNoTextures_gimbal)->Unit(benchmark::kMillisecond);
BENCHMARK(LoadLevel_assimp)->Unit(benchmark::kMillisecond);
BENCHMARK(LoadBunny_gimbal)->Unit(benchmark::kMillisecond);
BENCHMARK(LoadBunny_assimp)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  return gimbal::bench::RunAndReport(
      argc, argv, Validate,
      {{"ctf_inyard without textures: gimbal / assimp", "LoadLevelNoTextures_gimbal",
        "LoadLevel_assimp", 0.0},
       {"ctf_inyard with textures: gimbal / assimp (no textures)", "LoadLevel_gimbal",
        "LoadLevel_assimp", 0.0},
       {"bunny.obj: gimbal / assimp", "LoadBunny_gimbal", "LoadBunny_assimp", 0.0}});
}
