#include "gimbal/io/quake3.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include <zip.h>

#if defined(__linux__)
#include <sys/resource.h>
#endif

#include "gimbal/core/error.hpp"
#include "gimbal/math/plane3.hpp"

namespace gimbal {
namespace {

const std::string kBase = GIMBAL_DATA_DIR "/usr/share/games/openarena/baseoa/";
const std::string kMaps = kBase + "pak1-maps.pk3";

bool HaveData() { return std::filesystem::exists(kMaps); }
#define REQUIRE_DATA() \
  if (!HaveData()) GTEST_SKIP() << "run scripts/fetch-data for " << kMaps

// Expected values below were counted independently by tests/oracles/quake3_counts.py (zipfile +
// struct; the test oracles.quake3_counts runs it with --check) reading the same pk3:
//   oa_dm1:     902 faces = 882 polygon + 10 mesh + 0 patch + 10 billboard; 8,284 vertices and
//               7,532 triangles from polygon/mesh faces; 74 entities (7 info_player_deathmatch,
//               1 info_player_start, 0 light); 31 textures used, 27 found in pak1-maps,
//               pak0 or pak4-textures (.tga or .jpg), 4 missing (images only: shaders off, see
//               quake3_shader_level_test.cpp for them); 101 (texture, lightmap)
//               pairs; 14 lightmaps.
//   ctf_inyard: 5,348 faces = 4,664 polygon + 0 mesh + 212 patch (388 3x3 pieces) + 472
//               billboard; 28,192 polygon vertices, 16,932 polygon triangles; 309 entities
//               (10 deathmatch + 11 red + 11 blue spawns); 55 textures used, 47 found, 8
//               missing; 710 pairs; 78 lightmaps. Stored normals: every non-degenerate stored
//               triangle has (b - a) ^ (c - a) opposite the face normal in Quake's frame.
TEST(Quake3, Oa_dm1CountsMatchIndependentReader) {
  REQUIRE_DATA();
  Quake3Stats st;
  Quake3Options o;
  o.loadShaders = false;
  const Scene s = LoadQuake3(kMaps + ":maps/oa_dm1.bsp", o, &st);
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
    if (m.nodraw) continue;  // by the compiler's nodraw flag: no texture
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
    o.loadShaders = false;  // image files only (the shaders' counts: quake3_shader_level_test)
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

// ---- crafted archives ----

uint32_t Crc32(const std::vector<uint8_t>& bytes) {
  uint32_t c = 0xFFFFFFFFu;
  for (uint8_t b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

void Put16(std::vector<uint8_t>& v, uint64_t x) { Bsp::Put(v, static_cast<uint16_t>(x)); }
void Put32(std::vector<uint8_t>& v, uint64_t x) { Bsp::Put(v, static_cast<uint32_t>(x)); }

// One ZIP entry written byte by byte, so that its headers can lie. By default they tell the
// truth; sizes of 4 GiB or more are written as ZIP64 extra fields.
struct ZipEntry {
  std::string name = "maps/x.bsp";
  std::vector<uint8_t> data = Bsp().Bytes();
  bool deflate = true;  // as deflate "stored" blocks (method 8), else method 0
  std::optional<uint64_t> size, packed, localSize, localPacked;
  std::optional<uint32_t> crc;

  std::vector<uint8_t> Payload() const {
    if (!deflate) return data;
    std::vector<uint8_t> out;
    size_t at = 0;
    do {  // blocks of BFINAL, BTYPE 00, LEN, NLEN, bytes
      const size_t n = std::min<size_t>(65535, data.size() - at);
      out.push_back(at + n == data.size() ? 1 : 0);
      Put16(out, n);
      Put16(out, ~n & 0xFFFF);
      out.insert(out.end(), data.begin() + static_cast<ptrdiff_t>(at),
                 data.begin() + static_cast<ptrdiff_t>(at + n));
      at += n;
    } while (at < data.size());
    return out;
  }
};

// Local header, data, central directory and end record for one entry.
std::vector<uint8_t> ZipBytes(const ZipEntry& e) {
  const std::vector<uint8_t> payload = e.Payload();
  const uint32_t crc = e.crc.value_or(Crc32(e.data));
  const uint64_t size = e.size.value_or(e.data.size()), packed = e.packed.value_or(payload.size());
  const uint64_t localSize = e.localSize.value_or(size);
  const uint64_t localPacked = e.localPacked.value_or(packed);
  constexpr uint64_t kSee64 = 0xFFFFFFFFu;
  auto header = [&](std::vector<uint8_t>& out, bool local, uint64_t sz, uint64_t pk) {
    // ZIP64: a local header must carry both sizes there; a central one carries what overflows.
    const bool wide = sz >= kSee64 || pk >= kSee64;
    std::vector<uint8_t> extra;
    if (wide) {
      Put16(extra, 1);
      Put16(extra, local || pk >= kSee64 ? 16 : 8);
      Bsp::Put(extra, sz);
      if (local || pk >= kSee64) Bsp::Put(extra, pk);
    }
    Put32(out, local ? 0x04034b50 : 0x02014b50);
    if (!local) Put16(out, wide ? 45 : 20);  // made by
    Put16(out, wide ? 45 : 20);              // needed
    Put16(out, 0);                           // flags
    Put16(out, e.deflate ? 8 : 0);
    Put16(out, 0);     // time
    Put16(out, 0x21);  // date: 1980-01-01
    Put32(out, crc);
    Put32(out, wide && (local || pk >= kSee64) ? kSee64 : pk);
    Put32(out, wide ? kSee64 : sz);
    Put16(out, e.name.size());
    Put16(out, extra.size());
    if (!local) {
      for (int k = 0; k < 3; ++k) Put16(out, 0);  // comment, disk, internal attributes
      Put32(out, 0);                              // external attributes
      Put32(out, 0);                              // the local header's offset
    }
    out.insert(out.end(), e.name.begin(), e.name.end());
    out.insert(out.end(), extra.begin(), extra.end());
  };
  std::vector<uint8_t> out;
  header(out, true, localSize, localPacked);
  out.insert(out.end(), payload.begin(), payload.end());
  const size_t directory = out.size();
  header(out, false, size, packed);
  const size_t directoryBytes = out.size() - directory;
  Put32(out, 0x06054b50);
  Put16(out, 0);
  Put16(out, 0);
  Put16(out, 1);
  Put16(out, 1);
  Put32(out, directoryBytes);
  Put32(out, directory);
  Put16(out, 0);
  return out;
}

// Loads "ARCHIVE:maps/x.bsp" and returns the LoadError's message ("" if none was thrown).
std::string LoadArchiveError(const std::string& file, const ZipEntry& e) {
  const std::string path = WriteTemp(file, ZipBytes(e));
  std::string what;
  try {
    LoadQuake3(path + ":maps/x.bsp");
  } catch (const LoadError& error) {
    what = error.what();
  }
  std::filesystem::remove(path);
  return what;
}

TEST(Quake3Archive, CraftedArchivesLoad) {
  EXPECT_EQ(ZipEntry().data.size(), 545u);  // the crafted BSP, as the messages below count it
  for (bool deflate : {true, false}) {
    ZipEntry e;
    e.deflate = deflate;
    const std::string path = WriteTemp("gimbal_q3_ok.pk3", ZipBytes(e));
    Scene s;
    ASSERT_NO_THROW(s = LoadQuake3(path + ":maps/x.bsp")) << deflate;
    EXPECT_EQ(s.meshes[0].TriangleCount(), 1u);
    std::filesystem::remove(path);
  }
}

// Each problem is refused with one line naming the archive (and the entry, once the central
// directory has been read) and what is wrong.
struct ArchiveCase {
  const char* label;
  ZipEntry entry;
  const char* phrase;
  bool namesEntry = true;
};

std::vector<ArchiveCase> LyingArchives() {
  std::vector<ArchiveCase> cases;
  constexpr bool kEntry = true, kArchive = false;  // what the message names
  auto add = [&](const char* label, bool namesEntry, const char* phrase, auto edit) {
    ZipEntry e;
    edit(e);
    cases.push_back({label, e, phrase, namesEntry});
  };
  // (a) Both headers claim 4 GiB (as ZIP64) for a few hundred bytes of deflate data.
  add("4 GiB", kEntry, "is too large", [](ZipEntry& e) { e.size = 4ull << 30; });
  // Under the fixed cap, but far beyond what that much deflate data can expand to.
  add("400 MiB", kEntry, "more than deflate's 1032:1 allows",
      [](ZipEntry& e) { e.size = 400ull << 20; });
  add("stored", kEntry, "stored entry states", [](ZipEntry& e) {
    e.deflate = false;
    e.size = 100000;
  });
  // A compressed size past the central directory: libzip's consistency check refuses the archive.
  add("packed beyond", kArchive, "not a ZIP archive", [](ZipEntry& e) { e.packed = 1u << 20; });
  // (b) The compressed size cuts the deflate stream short (in both headers) ...
  add("truncated", kEntry, "entry ends after 270 of its stated 545 bytes",
      [](ZipEntry& e) { e.packed = e.Payload().size() / 2; });
  // ... or the stated size is larger, or smaller, than the data.
  add("short", kEntry, "entry ends after 545 of its stated 1545 bytes",
      [](ZipEntry& e) { e.size = e.data.size() + 1000; });
  add("long", kEntry, "entry holds more than its stated 272 bytes",
      [](ZipEntry& e) { e.size = e.data.size() / 2; });
  // (c) The data does not match its CRC.
  add("crc", kEntry, "fails its CRC check", [](ZipEntry& e) { e.crc = Crc32(e.data) ^ 0x10u; });
  // (d) The local header disagrees with the central directory.
  add("local size", kArchive, "inconsistent ZIP archive", [](ZipEntry& e) { e.localSize = 12345; });
  add("local packed", kArchive, "inconsistent ZIP archive",
      [](ZipEntry& e) { e.localPacked = 77; });
  return cases;
}

TEST(Quake3Archive, LyingSizesAndBadDataAreLoadErrors) {
  for (const ArchiveCase& c : LyingArchives()) {
    SCOPED_TRACE(c.label);
    const std::string what = LoadArchiveError("gimbal_q3_lying.pk3", c.entry);
    const std::string path =
        (std::filesystem::temp_directory_path() / "gimbal_q3_lying.pk3").string();
    EXPECT_NE(what.find(c.namesEntry ? path + ":maps/x.bsp: " : path + ": "), std::string::npos)
        << what;
    EXPECT_NE(what.find(c.phrase), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

// With the process's data segment limited to what it uses plus 64 MiB, every lying archive
// still fails with a LoadError, not with bad_alloc: nothing is allocated for a stated size.
TEST(Quake3ArchiveDeathTest, LyingSizesAllocateLittle) {
#if !defined(__linux__) || defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "needs Linux's RLIMIT_DATA (the sanitizer reserves its own memory)";
#else
  const std::vector<ArchiveCase> cases = LyingArchives();
  auto run = [&] {
    uint64_t dataKiB = 0;
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind("VmData:", 0) == 0) dataKiB = std::strtoull(line.c_str() + 7, nullptr, 10);
    const rlimit limit{static_cast<rlim_t>((dataKiB << 10) + (64ull << 20)), RLIM_INFINITY};
    if (dataKiB == 0 || setrlimit(RLIMIT_DATA, &limit) != 0) std::_Exit(3);
    int loadErrors = 0;
    for (const ArchiveCase& c : cases) {
      try {
        loadErrors += !LoadArchiveError("gimbal_q3_small.pk3", c.entry).empty();
      } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "bad_alloc: %s\n", c.label);
        std::_Exit(2);
      }
    }
    std::_Exit(loadErrors == static_cast<int>(cases.size()) ? 0 : 1);
  };
  EXPECT_EXIT(run(), testing::ExitedWithCode(0), "");
#endif
}

TEST(Quake3Bad, FromMemoryNamesTheBuffer) {
  const std::vector<uint8_t> bytes = {'I', 'B', 'S', 'P'};
  EXPECT_THROW(LoadQuake3FromMemory("buffer", bytes), LoadError);
}

}  // namespace
// ---- the collision world ----

// A box brush (Quake x in [0, 2], y in [0, 4], z in [0, 8]) in the back leaf of one node, owned
// by the world model, and a second brush owned by a brush entity (model 1) in the same leaf.
Bsp WithBox() {
  Bsp b;
  b.lumps[1][68] = 1;  // the texture's contents: CONTENTS_SOLID
  const float planes[6][4] = {{1, 0, 0, 2},  {-1, 0, 0, 0}, {0, 1, 0, 4},
                              {0, -1, 0, 0}, {0, 0, 1, 8},  {0, 0, -1, 0}};
  for (const auto& p : planes)
    for (float f : p) Bsp::Put(b.lumps[2], f);
  for (int i : {0, -1, -2, 0, 0, 0, 0, 0, 0}) Bsp::Put(b.lumps[3], i);  // plane 0: leaves 0, 1
  for (int leaf = 0; leaf < 2; ++leaf)
    for (int i : {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, leaf == 1 ? 0 : 2, leaf == 1 ? 2 : 0})
      Bsp::Put(b.lumps[4], i);
  for (int i : {0, 1}) Bsp::Put(b.lumps[6], i);
  for (int model = 0; model < 2; ++model) {
    for (int i = 0; i < 6; ++i) Bsp::Put(b.lumps[7], 0.0f);
    for (int i : {0, model == 0 ? 1 : 0, model, 1}) Bsp::Put(b.lumps[7], i);
  }
  for (int brush = 0; brush < 2; ++brush)
    for (int i : {0, 6, 0}) Bsp::Put(b.lumps[8], i);
  for (int side = 0; side < 6; ++side)
    for (int i : {side, 0}) Bsp::Put(b.lumps[9], i);
  return b;
}

TEST(Quake3, CraftedCollisionWorldIsKeptInGimbalsFrame) {
  const std::string path = WriteTemp("gimbal_q3_box.bsp", WithBox().Bytes());
  const Scene s = LoadQuake3(path);
  const BrushWorld& w = s.collision;
  ASSERT_EQ(w.planes.size(), 6u);
  // Quake's (0, 1, 0) . p = 4 is gimbal's (0, 0, 1) . p - 4 = 0.
  EXPECT_EQ(w.planes[2].n.z, 1.0f);
  EXPECT_EQ(w.planes[2].n.y, 0.0f);
  EXPECT_EQ(w.planes[2].d, -4.0f);
  EXPECT_EQ(w.planes[4].n.y, 1.0f);
  ASSERT_EQ(w.nodes.size(), 1u);
  EXPECT_EQ(w.nodes[0].children[0], -1);
  EXPECT_EQ(w.nodes[0].children[1], -2);
  ASSERT_EQ(w.leaves.size(), 2u);
  ASSERT_EQ(w.brushes.size(), 1u);  // model 1's brush is not part of the world
  EXPECT_EQ(w.brushes[0].sideCount, 6u);
  EXPECT_EQ(w.brushes[0].contents, kContentsSolid);
  EXPECT_EQ(w.leaves[0].leafBrushCount, 0u);
  ASSERT_EQ(w.leaves[1].leafBrushCount, 1u);  // brush 1 dropped from the leaf's list
  EXPECT_EQ(w.leafBrushes[w.leaves[1].firstLeafBrush], 0u);
  std::filesystem::remove(path);
}

TEST(Quake3Bad, CollisionWorldProblems) {
  auto expect = [](const char* file, auto edit, const std::string& phrase) {
    Bsp b = WithBox();
    edit(b);
    ExpectLoadError(file, b.Bytes(), phrase);
  };
  auto put = [](std::vector<uint8_t>& lump, size_t at, auto value) {
    std::memcpy(lump.data() + at, &value, sizeof(value));
  };
  expect(
      "gimbal_q3_cplane.bsp", [&](Bsp& b) { put(b.lumps[3], 0, 6); },
      "node plane index out of range");
  expect(
      "gimbal_q3_cchild.bsp", [&](Bsp& b) { put(b.lumps[3], 4, 0); },
      "children follow their parent");
  expect(
      "gimbal_q3_cleaf.bsp", [&](Bsp& b) { put(b.lumps[3], 8, -3); },
      "node leaf index out of range");
  expect(
      "gimbal_q3_clbr.bsp", [&](Bsp& b) { put(b.lumps[4], 48 + 44, 3); },
      "leaf brush range out of bounds");
  expect(
      "gimbal_q3_clbi.bsp", [&](Bsp& b) { put(b.lumps[6], 4, 2); },
      "leaf brush index out of range");
  expect(
      "gimbal_q3_cside.bsp", [&](Bsp& b) { put(b.lumps[8], 4, 7); },
      "brush side range out of bounds");
  expect(
      "gimbal_q3_cmany.bsp",
      [&](Bsp& b) {
        put(b.lumps[8], 4, 1025);
        b.lumps[9].resize(8 * 1025);
      },
      "brush has more than 1024 sides");
  expect(
      "gimbal_q3_ctex.bsp", [&](Bsp& b) { put(b.lumps[8], 8, 1); },
      "brush texture index out of range");
  expect(
      "gimbal_q3_csplane.bsp", [&](Bsp& b) { put(b.lumps[9], 8, -1); },
      "brush side plane index out of range");
  expect(
      "gimbal_q3_cmodel.bsp", [&](Bsp& b) { put(b.lumps[7], 36, 3); },
      "world model brush range out of bounds");
  expect(
      "gimbal_q3_cunit.bsp", [&](Bsp& b) { put(b.lumps[2], 0, 0.5f); },
      "plane normal is not of unit length");
  expect(
      "gimbal_q3_cnan.bsp",
      [&](Bsp& b) { put(b.lumps[2], 12, std::numeric_limits<float>::infinity()); },
      "non-finite plane");
}

// Real levels: the world's brushes, and the patches the game collides with.
TEST(Quake3, CtfInyardKeepsItsCollisionWorld) {
  REQUIRE_DATA();
  Quake3Options o;
  o.loadTextures = false;
  o.patchLevel = 2;
  const Scene s = LoadQuake3(kMaps + ":maps/ctf_inyard.bsp", o);
  const BrushWorld& w = s.collision;
  EXPECT_GT(w.nodes.size(), 1000u);
  EXPECT_GT(w.brushes.size(), 1000u);
  size_t solid = 0;
  for (const Brush& b : w.brushes) solid += (b.contents & kContentsMoveSolid) != 0;
  EXPECT_GT(solid, w.brushes.size() / 2);
  EXPECT_EQ(w.patchMesh, 0);
  EXPECT_GT(w.patchIndices.size(), 0u);
  EXPECT_EQ(w.patchIndices.size() % 3, 0u);
  for (uint32_t i : w.patchIndices) ASSERT_LT(i, s.meshes[0].positions.size());
  for (const plane3& p : w.planes) ASSERT_NEAR(p.n.Mag(), 1.0f, 1e-5f);
}

}  // namespace gimbal
