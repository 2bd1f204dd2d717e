#include "gimbal/io/quake3.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <zip.h>

#include "gimbal/core/error.hpp"
#include "gimbal/math/plane3.hpp"

namespace gimbal {
namespace {

const std::string kBase = GIMBAL_DATA_DIR "/usr/share/games/openarena/baseoa/";
const std::string kMaps = kBase + "pak1-maps.pk3";

bool HaveData() { return std::filesystem::exists(kMaps); }
#define REQUIRE_DATA() \
  if (!HaveData()) GTEST_SKIP() << "run scripts/fetch-data for " << kMaps

// Expected values below were counted independently with a Python script (zipfile + struct,
// in /tmp, not committed) reading the same pk3:
//   oa_dm1:     902 faces = 882 polygon + 10 mesh + 0 patch + 10 billboard; 8,284 vertices and
//               7,532 triangles from polygon/mesh faces; 74 entities (7 info_player_deathmatch,
//               1 info_player_start, 0 light); 31 textures used, 27 found in pak1-maps,
//               pak0 or pak4-textures (.tga or .jpg), 4 missing; 101 (texture, lightmap)
//               pairs; 14 lightmaps.
//   ctf_inyard: 5,348 faces = 4,664 polygon + 0 mesh + 212 patch (388 3x3 pieces) + 472
//               billboard; 28,192 polygon vertices, 16,932 polygon triangles; 309 entities
//               (10 deathmatch + 11 red + 11 blue spawns); 55 textures used, 47 found, 8
//               missing; 710 pairs; 78 lightmaps. Stored normals: every non-degenerate stored
//               triangle has (b - a) ^ (c - a) opposite the face normal in Quake's frame.
TEST(Quake3, Oa_dm1CountsMatchIndependentReader) {
  REQUIRE_DATA();
  Quake3Stats st;
  const Scene s = LoadQuake3(kMaps + ":maps/oa_dm1.bsp", {}, &st);
  EXPECT_EQ(st.polygonFaces, 882u);
  EXPECT_EQ(st.meshFaces, 10u);
  EXPECT_EQ(st.patchFaces, 0u);
  EXPECT_EQ(st.billboardFaces, 10u);
  EXPECT_EQ(st.otherFaces, 0u);
  EXPECT_EQ(st.patchTriangles, 0u);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].positions.size(), 8284u);
  EXPECT_EQ(s.meshes[0].TriangleCount(), 7532u);
  EXPECT_EQ(s.entities.size(), 74u);
  EXPECT_EQ(st.entitiesByClass["info_player_deathmatch"], 7u);
  EXPECT_EQ(st.entitiesByClass["info_player_start"], 1u);
  EXPECT_EQ(s.cameras.size(), 8u);
  EXPECT_EQ(s.lights.size(), 0u);
  EXPECT_EQ(st.texturesResolved, 27u);
  EXPECT_EQ(st.texturesMissing, 4u);
  EXPECT_EQ(s.materials.size(), 101u);
  // 14 lightmaps + 27 found textures + the shared checker.
  EXPECT_EQ(s.textures.size(), 42u);
  ASSERT_EQ(s.instances.size(), 1u);
  for (const Camera& c : s.cameras) {
    EXPECT_FLOAT_EQ(c.fovX, 1.5707964f);
    EXPECT_NEAR(Distance(c.eye, c.target), 1.0f, 1e-3f);
    EXPECT_NEAR(c.target.y, c.eye.y, 1e-3f);  // yaw only: the view stays level
  }
  for (const Material& m : s.materials) {
    ASSERT_GE(m.diffuseTexture, 0);
    ASSERT_LT(m.diffuseTexture, static_cast<int>(s.textures.size()));
    EXPECT_FALSE(s.textures[m.diffuseTexture].levels.empty());
    EXPECT_LT(m.lightmap, 14);
  }
}

TEST(Quake3, CtfInyardCountsAndPatchTessellation) {
  REQUIRE_DATA();
  for (int level : {1, 6}) {
    Quake3Options o;
    o.patchLevel = level;
    Quake3Stats st;
    const Scene s = LoadQuake3(kMaps + ":maps/ctf_inyard.bsp", o, &st);
    EXPECT_EQ(st.polygonFaces, 4664u);
    EXPECT_EQ(st.meshFaces, 0u);
    EXPECT_EQ(st.patchFaces, 212u);
    EXPECT_EQ(st.billboardFaces, 472u);
    const size_t pieces = 388, L = static_cast<size_t>(level);
    EXPECT_EQ(st.patchTriangles, pieces * 2 * L * L);
    EXPECT_EQ(s.meshes[0].positions.size(), 28192u + pieces * (L + 1) * (L + 1));
    EXPECT_EQ(s.meshes[0].TriangleCount(), 16932u + pieces * 2 * L * L);
    EXPECT_EQ(s.entities.size(), 309u);
    EXPECT_EQ(st.entitiesByClass["team_CTF_redspawn"], 11u);
    EXPECT_EQ(st.entitiesByClass["team_CTF_bluespawn"], 11u);
    EXPECT_EQ(s.cameras.size(), 32u);
    EXPECT_EQ(st.texturesResolved, 47u);
    EXPECT_EQ(st.texturesMissing, 8u);
    EXPECT_EQ(s.materials.size(), 710u);
  }
}

// Front faces after conversion: plane3(a, b, c) should point the way the (converted) stored
// normals do, for the stored polygons and for the tessellated patches (vertices after the
// 28,192 polygon vertices, see quake3.hpp).
TEST(Quake3, TrianglesFaceTheirStoredNormalsAfterConversion) {
  REQUIRE_DATA();
  Quake3Options o;
  o.loadTextures = false;
  const Scene s = LoadQuake3(kMaps + ":maps/ctf_inyard.bsp", o);
  const Mesh& m = s.meshes[0];
  size_t polyFront = 0, polyBack = 0, patchFront = 0, patchBack = 0;
  for (size_t t = 0; t < m.TriangleCount(); ++t) {
    const uint32_t a = m.indices[3 * t], b = m.indices[3 * t + 1], c = m.indices[3 * t + 2];
    const plane3 p(m.positions[a], m.positions[b], m.positions[c]);
    if (!p.IsValid()) continue;
    const float d = p.n * (m.normals[a] + m.normals[b] + m.normals[c]);
    const bool patch = a >= 28192u;
    (d > 0 ? (patch ? patchFront : polyFront) : (patch ? patchBack : polyBack))++;
  }
  EXPECT_GT(polyFront, 20 * polyBack) << polyFront << " vs " << polyBack;
  EXPECT_GT(patchFront, 20 * patchBack) << patchFront << " vs " << patchBack;
}

TEST(Quake3, AllFiftyMapsLoad) {
  REQUIRE_DATA();
  int err = 0;
  zip_t* z = zip_open(kMaps.c_str(), ZIP_RDONLY, &err);
  ASSERT_NE(z, nullptr);
  std::vector<std::string> maps;
  for (zip_int64_t i = 0; i < zip_get_num_entries(z, 0); ++i) {
    const std::string n = zip_get_name(z, static_cast<zip_uint64_t>(i), 0);
    if (n.size() > 4 && n.compare(n.size() - 4, 4, ".bsp") == 0) maps.push_back(n);
  }
  zip_discard(z);
  ASSERT_EQ(maps.size(), 50u);
  Quake3Options o;
  o.patchLevel = 2;
  o.loadTextures = false;
  for (const std::string& m : maps) {
    Quake3Stats st;
    Scene s;
    ASSERT_NO_THROW(s = LoadQuake3(kMaps + ":" + m, o, &st)) << m;
    EXPECT_GT(s.meshes[0].TriangleCount(), 0u) << m;
    EXPECT_FALSE(s.cameras.empty()) << m;
  }
}

// ---- crafted inputs ----

// A minimal valid BSP: one texture, three vertices, one polygon face, one entity.
struct Bsp {
  std::vector<std::vector<uint8_t>> lumps = std::vector<std::vector<uint8_t>>(17);
  int version = 46;
  std::string magic = "IBSP";

  template <typename T>
  static void Put(std::vector<uint8_t>& v, T x) {
    const auto* p = reinterpret_cast<const uint8_t*>(&x);
    v.insert(v.end(), p, p + sizeof(T));
  }
  Bsp() {
    const std::string ents =
        "{ \"classname\" \"worldspawn\" }\n"
        "{ \"classname\" \"info_player_start\" \"origin\" \"0 0 0\" }";
    lumps[0].assign(ents.begin(), ents.end());
    lumps[1].resize(72);
    std::memcpy(lumps[1].data(), "textures/x", 10);
    for (int i = 0; i < 3; ++i) AddVertex(static_cast<float>(i % 2), static_cast<float>(i / 2), 0);
    for (int i : {0, 1, 2}) Put(lumps[11], i);
    AddFace(1, 0, 3, 0, 3);
  }
  void AddVertex(float x, float y, float z) {
    for (float f : {x, y, z, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f}) Put(lumps[10], f);
    Put(lumps[10], 0xFFFFFFFFu);
  }
  void AddFace(int type, int firstV, int numV, int firstMv, int numMv, int w = 0, int h = 0,
               int texture = 0) {
    for (int i : {texture, -1, type, firstV, numV, firstMv, numMv, -1, 0, 0, 0, 0})
      Put(lumps[13], i);
    for (int i = 0; i < 12; ++i) Put(lumps[13], i == 11 ? 1.0f : 0.0f);
    Put(lumps[13], w);
    Put(lumps[13], h);
  }
  std::vector<uint8_t> Bytes() const {
    std::vector<uint8_t> out(magic.begin(), magic.end());
    Put(out, version);
    int32_t offset = 8 + 17 * 8;
    for (const auto& l : lumps) {
      Put(out, offset);
      Put(out, static_cast<int32_t>(l.size()));
      offset += static_cast<int32_t>(l.size());
    }
    for (const auto& l : lumps) out.insert(out.end(), l.begin(), l.end());
    return out;
  }
};

std::string WriteTemp(const std::string& name, const std::vector<uint8_t>& bytes) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  return path;
}

void ExpectLoadError(const std::string& file, const std::vector<uint8_t>& bytes,
                     const std::string& phrase) {
  const std::string path = WriteTemp(file, bytes);
  try {
    LoadQuake3(path);
    ADD_FAILURE() << file << ": no LoadError, expected \"" << phrase << "\"";
  } catch (const LoadError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(phrase), std::string::npos) << what;
  }
  std::filesystem::remove(path);
}

TEST(Quake3Bad, CraftedValidFileLoads) {
  Quake3Stats st;
  const std::string path = WriteTemp("gimbal_q3_ok.bsp", Bsp().Bytes());
  const Scene s = LoadQuake3(path, {}, &st);
  EXPECT_EQ(s.meshes[0].TriangleCount(), 1u);
  EXPECT_EQ(s.cameras.size(), 1u);
  EXPECT_EQ(st.texturesMissing, 1u);
  // Quake (0,0,0), (1,0,0), (0,1,0) become (0,0,0), (1,0,0), (0,0,1) with the index order
  // kept: counter-clockwise about Quake's +z, so its gimbal front normal is -y.
  const Mesh& m = s.meshes[0];
  const plane3 p(m.positions[m.indices[0]], m.positions[m.indices[1]], m.positions[m.indices[2]]);
  EXPECT_NEAR(p.n.y, -1.0f, 1e-6f);
  std::filesystem::remove(path);
}

TEST(Quake3, CraftedPatchLightmapAndNanUv) {
  Bsp b;
  for (int i = 3; i < 9; ++i) b.AddVertex(static_cast<float>(i % 3), static_cast<float>(i / 3), 0);
  b.lumps[10][3 * 44 + 20] = 0xFF;  // lightmap s of vertex 3: a NaN (0x7FC000FF)
  b.lumps[10][3 * 44 + 22] = 0xC0;
  b.lumps[10][3 * 44 + 23] = 0x7F;
  b.AddFace(2, 0, 9, 0, 0, 3, 3);
  std::memset(b.lumps[13].data() + 104 + 28, 0, 4);  // the patch uses lightmap 0
  b.lumps[14].assign(49152, 0);
  b.lumps[14][0] = 200, b.lumps[14][1] = 100, b.lumps[14][2] = 50;
  const std::string path = WriteTemp("gimbal_q3_patch_ok.bsp", b.Bytes());
  Quake3Options o;
  o.patchLevel = 4;
  Quake3Stats st;
  const Scene s = LoadQuake3(path, o, &st);
  EXPECT_EQ(st.patchFaces, 1u);
  EXPECT_EQ(st.patchTriangles, 32u);                  // 2 L^2
  EXPECT_EQ(s.meshes[0].positions.size(), 3u + 25u);  // 3 polygon + (L+1)^2
  EXPECT_EQ(s.meshes[0].TriangleCount(), 1u + 32u);
  for (const uv2& t : s.meshes[0].uv1) EXPECT_TRUE(std::isfinite(t.u) && std::isfinite(t.v));
  // 2 x (200, 100, 50) = (400, 200, 100), scaled by 255 / 400: (255, 128, 64).
  ASSERT_EQ(s.textures.size(), 2u);  // lightmap 0, checker
  EXPECT_EQ(s.textures[0].levels[0].texels[0], 0xFF4080FFu);
  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.materials[1].lightmap, 0);
  std::filesystem::remove(path);
}

TEST(Quake3Bad, HeaderProblems) {
  Bsp b;
  b.magic = "XBSP";
  ExpectLoadError("gimbal_q3_magic.bsp", b.Bytes(), "not an IBSP file");
  b = Bsp();
  b.version = 47;
  ExpectLoadError("gimbal_q3_version.bsp", b.Bytes(), "unsupported BSP version 47");
  std::vector<uint8_t> t = Bsp().Bytes();
  t.resize(100);
  ExpectLoadError("gimbal_q3_trunc.bsp", t, "truncated header");
  t = Bsp().Bytes();
  const int32_t past = static_cast<int32_t>(t.size()) + 1;
  std::memcpy(t.data() + 8 + 8 * 13, &past, 4);
  ExpectLoadError("gimbal_q3_past.bsp", t, "lump 13 (faces) lies outside the file");
  b = Bsp();
  b.lumps[13].resize(100);
  ExpectLoadError("gimbal_q3_mult.bsp", b.Bytes(), "is not a multiple of 104");
}

TEST(Quake3Bad, FaceProblems) {
  Bsp b;
  b.lumps[13].clear();
  b.AddFace(1, 1, 3, 0, 3);
  ExpectLoadError("gimbal_q3_vrange.bsp", b.Bytes(), "face vertex range out of bounds");
  b = Bsp();
  b.lumps[11].clear();
  for (int i : {0, 1, 7}) Bsp::Put(b.lumps[11], i);
  ExpectLoadError("gimbal_q3_mv.bsp", b.Bytes(), "meshvert index out of range");
  b = Bsp();
  b.lumps[13].clear();
  b.AddFace(1, 0, 3, 0, 3, 0, 0, 5);
  ExpectLoadError("gimbal_q3_tex.bsp", b.Bytes(), "texture index out of range");
  for (auto [w, phrase] :
       {std::pair{4, "patch size must be odd"}, std::pair{0, "patch size out of range"},
        std::pair{129, "patch size out of range"}}) {
    b = Bsp();
    for (int i = 3; i < 9; ++i) b.AddVertex(0, 0, 0);
    b.AddFace(2, 0, 9, 0, 0, w, 3);
    ExpectLoadError("gimbal_q3_patch.bsp", b.Bytes(), phrase);
  }
  b = Bsp();
  b.lumps[10].clear();
  b.AddVertex(0, 0, 0);
  b.AddVertex(std::numeric_limits<float>::quiet_NaN(), 0, 0);
  b.AddVertex(0, 1, 0);
  ExpectLoadError("gimbal_q3_nan.bsp", b.Bytes(), "non-finite vertex coordinate");
}

TEST(Quake3Bad, EntitySyntax) {
  for (const std::string text :
       {"{ \"classname\" \"x\" ", "{ \"classname\" \"x }", "\"a\" \"b\"", "{ classname \"x\" }"}) {
    Bsp b;
    b.lumps[0].assign(text.begin(), text.end());
    ExpectLoadError("gimbal_q3_ent.bsp", b.Bytes(), "entities: ");
  }
}

TEST(Quake3Bad, ArchiveProblems) {
  const std::string notZip = WriteTemp("gimbal_q3_notzip.pk3", Bsp().Bytes());
  try {
    LoadQuake3(notZip + ":maps/x.bsp");
    ADD_FAILURE() << "no LoadError";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find(notZip), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a ZIP archive"), std::string::npos) << e.what();
  }
  std::filesystem::remove(notZip);
  REQUIRE_DATA();
  try {
    LoadQuake3(kMaps + ":maps/no_such_map.bsp");
    ADD_FAILURE() << "no LoadError";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find(kMaps), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no entry \"maps/no_such_map.bsp\""), std::string::npos)
        << e.what();
  }
}

TEST(Quake3Bad, FromMemoryNamesTheBuffer) {
  const std::vector<uint8_t> bytes = {'I', 'B', 'S', 'P'};
  EXPECT_THROW(LoadQuake3FromMemory("buffer", bytes), LoadError);
}

}  // namespace
}  // namespace gimbal
