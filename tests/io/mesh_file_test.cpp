#include "gimbal/io/mesh_file.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "gimbal/core/error.hpp"
#include "gimbal/io/image.hpp"
#include "gimbal/math/plane3.hpp"
#include "gimbal/scene/primitives.hpp"

namespace gimbal {
namespace {

const std::string kModels = GIMBAL_DATA_DIR "/usr/share/glmark2/models/";

bool HaveData() { return std::filesystem::exists(kModels + "bunny.obj"); }
#define REQUIRE_DATA() \
  if (!HaveData()) GTEST_SKIP() << "run scripts/fetch-data for " << kModels

// A fresh folder per test under the system temp folder, removed afterwards.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : dir_(std::filesystem::temp_directory_path() / ("gimbal_mesh_file_" + name)) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string Write(const std::string& file, const std::string& text) const {
    const auto p = dir_ / file;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  std::string Path(const std::string& file) const { return (dir_ / file).string(); }

 private:
  std::filesystem::path dir_;
};

// A unit cube centred on (0.5, 0.5, 0.5) in the file's right-handed frame, every quad
// counter-clockwise seen from outside (OpenGL's / Assimp's front faces).
const char* kCubeObj = R"(v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 4 8 7 3
f 1 5 8 4
f 2 3 7 6
)";

size_t DistinctPositions(const Mesh& m) {
  std::set<std::tuple<float, float, float>> s;
  for (const point3& p : m.positions) s.insert({p.x, p.y, p.z});
  return s.size();
}

// Every triangle's plane3(a, b, c), gimbal's front normal, points away from `centre`.
void ExpectOutward(const Mesh& m, const point3& centre) {
  for (size_t t = 0; t < m.TriangleCount(); ++t) {
    const point3& a = m.positions[m.indices[3 * t]];
    const point3& b = m.positions[m.indices[3 * t + 1]];
    const point3& c = m.positions[m.indices[3 * t + 2]];
    const plane3 pl(a, b, c);
    ASSERT_TRUE(pl.IsValid()) << "triangle " << t;
    EXPECT_GT(pl.n * ((a + b + c) / 3.0f - centre), 0.0f) << "triangle " << t << " faces inward";
  }
}

void ExpectLoadError(const std::string& path, const std::string& alsoContains = "") {
  try {
    (void)LoadMeshFile(path);
    ADD_FAILURE() << "no LoadError for " << path;
  } catch (const LoadError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    if (!alsoContains.empty()) {
      EXPECT_NE(what.find(alsoContains), std::string::npos) << what;
    }
  }
}

TEST(MeshFile, ExtensionsAnyCase) {
  for (const char* p :
       {"a.obj", "b.PLY", "dir/c.3Ds", "d.gltf", "e.GLB", "f.fbx", "g.stl", "h.dae", "i.off"}) {
    EXPECT_TRUE(IsMeshFileExtension(p)) << p;
  }
  for (const char* p : {"a.bsp", "b.pk3", "obj", "c.obj.txt", "d"}) {
    EXPECT_FALSE(IsMeshFileExtension(p)) << p;
  }
}

TEST(MeshFile, CubeWindingFacesOutwardInGimbalFrame) {
  TempDir dir("cube");
  MeshFileStats st;
  const Scene s = LoadMeshFile(dir.Write("cube.obj", kCubeObj), {}, &st);
  ASSERT_EQ(s.meshes.size(), 1u);
  const Mesh& m = s.meshes[0];
  EXPECT_EQ(m.TriangleCount(), 12u);
  EXPECT_EQ(st.triangles, 12u);
  // z negated: the cube now spans z in [-1, 0] and its centre is (0.5, 0.5, -0.5).
  const aabb3 box = m.Bounds();
  EXPECT_EQ(box.min, point3(0, 0, -1));
  EXPECT_EQ(box.max, point3(1, 1, 0));
  ExpectOutward(m, {0.5f, 0.5f, -0.5f});
  ASSERT_EQ(s.instances.size(), 1u);
  EXPECT_EQ(s.instances[0].world, matrix4::Identity);
}

TEST(MeshFile, CubeGetsHardEdges) {
  TempDir dir("cube_normals");
  MeshFileStats st;
  const Scene s = LoadMeshFile(dir.Write("cube.obj", kCubeObj), {}, &st);
  EXPECT_TRUE(st.normalsGenerated);
  const Mesh& m = s.meshes[0];
  // 8 corners x 3 faces: every corner is split into three vertices with the face normals.
  ASSERT_EQ(m.positions.size(), 24u);
  ASSERT_EQ(m.normals.size(), 24u);
  EXPECT_EQ(st.vertices, 24u);
  std::set<std::tuple<float, float, float, float, float, float>> pairs;
  for (size_t i = 0; i < 24; ++i) {
    const point3& p = m.positions[i];
    const point3& n = m.normals[i];
    pairs.insert({p.x, p.y, p.z, n.x, n.y, n.z});
  }
  EXPECT_EQ(pairs.size(), 24u);
  for (size_t t = 0; t < m.TriangleCount(); ++t) {
    const plane3 pl(m.positions[m.indices[3 * t]], m.positions[m.indices[3 * t + 1]],
                    m.positions[m.indices[3 * t + 2]]);
    for (int k = 0; k < 3; ++k) {
      const point3& n = m.normals[m.indices[3 * t + k]];
      EXPECT_NEAR(n * pl.n, 1.0f, 1e-6f) << "triangle " << t;
    }
  }
}

TEST(MeshFile, CreaseAngleAboveNinetySmoothsTheCube) {
  TempDir dir("cube_smooth");
  MeshFileOptions opt;
  opt.creaseAngleDegrees = 100.0f;
  const Scene s = LoadMeshFile(dir.Write("cube.obj", kCubeObj), opt);
  const Mesh& m = s.meshes[0];
  ASSERT_EQ(m.positions.size(), 8u);
  for (size_t i = 0; i < 8; ++i) {
    // Each corner averages three equal-angle faces: the diagonal away from the centre.
    const point3 radial = (m.positions[i] - point3(0.5f, 0.5f, -0.5f)).Normalized();
    EXPECT_NEAR(m.normals[i] * radial, 1.0f, 1e-5f);
  }
}

TEST(MeshFile, NoNormalsWhenGenerationIsOff) {
  TempDir dir("cube_off");
  MeshFileOptions opt;
  opt.generateNormals = false;
  MeshFileStats st;
  const Scene s = LoadMeshFile(dir.Write("cube.obj", kCubeObj), opt, &st);
  EXPECT_FALSE(st.normalsGenerated);
  EXPECT_TRUE(s.meshes[0].normals.empty());
  EXPECT_EQ(s.meshes[0].positions.size(), 8u);
}

TEST(MeshFile, TessellatedSphereGetsSmoothRadialNormals) {
  TempDir dir("sphere");
  const int rings = 48, segments = 96;
  std::string obj = "v 0 1 0\n";
  for (int r = 1; r < rings; ++r) {
    const double th = std::numbers::pi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double ph = 2 * std::numbers::pi * s / segments;
      obj += "v " + std::to_string(std::sin(th) * std::cos(ph)) + " " +
             std::to_string(std::cos(th)) + " " + std::to_string(std::sin(th) * std::sin(ph)) +
             "\n";
    }
  }
  obj += "v 0 -1 0\n";
  const int bottom = 2 + (rings - 1) * segments;
  auto at = [&](int r, int s) { return 2 + (r - 1) * segments + s % segments; };
  // Counter-clockwise seen from outside in the file's right-handed frame.
  for (int s = 0; s < segments; ++s) {
    obj += "f 1 " + std::to_string(at(1, s + 1)) + " " + std::to_string(at(1, s)) + "\n";
    obj += "f " + std::to_string(bottom) + " " + std::to_string(at(rings - 1, s)) + " " +
           std::to_string(at(rings - 1, s + 1)) + "\n";
  }
  for (int r = 1; r + 1 < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      obj += "f " + std::to_string(at(r, s)) + " " + std::to_string(at(r, s + 1)) + " " +
             std::to_string(at(r + 1, s + 1)) + " " + std::to_string(at(r + 1, s)) + "\n";
    }
  }
  const Scene sc = LoadMeshFile(dir.Write("sphere.obj", obj));
  const Mesh& m = sc.meshes[0];
  EXPECT_EQ(m.TriangleCount(), size_t(2 * segments * (rings - 1)));
  // Smooth everywhere: no vertex was split.
  EXPECT_EQ(m.positions.size(), size_t(bottom));
  ExpectOutward(m, point3::Zero);
  float worst = 1.0f;
  for (size_t i = 0; i < m.positions.size(); ++i) {
    worst = std::min(worst, m.normals[i] * m.positions[i].Normalized());
  }
  EXPECT_GT(worst, 0.9995f);  // within about 1.8 degrees of radial
}

TEST(MeshFile, NodeTransformConvertedToRowVectorLeftHanded) {
  // One triangle, node translated by (1, 2, 3) and turned 90 degrees about +y (right-handed:
  // +x goes to -z). In gimbal's frame the vertex (1, 0, 0) must land where the file puts it,
  // reflected: file (1,0,0) -> rotated (0,0,-1) -> translated (1,2,2) -> gimbal (1,2,-2).
  TempDir dir("gltf");
  const std::string gltf = R"({
  "asset": {"version": "2.0"},
  "scene": 0, "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0, "translation": [1, 2, 3], "rotation": [0, 0.70710678, 0, 0.70710678]}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 1]}],
  "bufferViews": [{"buffer": 0, "byteLength": 36}],
  "buffers": [{"byteLength": 36,
    "uri": "data:application/octet-stream;base64,AACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/"}]
})";
  const Scene s = LoadMeshFile(dir.Write("tri.gltf", gltf));
  ASSERT_EQ(s.instances.size(), 1u);
  const Mesh& m = s.meshes[size_t(s.instances[0].mesh)];
  ASSERT_EQ(m.TriangleCount(), 1u);
  const matrix4& w = s.instances[0].world;
  EXPECT_NEAR(w._41, 1.0f, 1e-6f);
  EXPECT_NEAR(w._42, 2.0f, 1e-6f);
  EXPECT_NEAR(w._43, -3.0f, 1e-6f);
  bool found = false;
  for (const point3& p : m.positions) {
    if (p == point3(1, 0, 0)) {
      found = true;
      const point3 q = p * w;
      EXPECT_NEAR(q.x, 1.0f, 1e-5f);
      EXPECT_NEAR(q.y, 2.0f, 1e-5f);
      EXPECT_NEAR(q.z, -2.0f, 1e-5f);
    }
  }
  EXPECT_TRUE(found);
}

TEST(MeshFile, MaterialTextureAndFlippedUv) {
  TempDir dir("material");
  Image img(2, 2, 0xFF0000FFu);  // red
  img.At(0, 0) = 0xFF00FF00u;    // green top-left texel
  WritePng(dir.Path("tex.png"), img);
  dir.Write("m.mtl",
            "newmtl shiny\nKd 0.25 0.5 0.75\nKa 0.1 0.2 0.3\nKs 1 1 1\nKe 0 0.5 0\nNs 32\n"
            "d 0.5\nmap_Kd tex.png\nnewmtl lost\nKd 1 1 1\nKs 1 1 1\nNs 0\nmap_Kd nowhere.png\n");
  const std::string obj =
      "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 1\nvt 1 1\nvt 0 0\nusemtl shiny\n"
      "f 1/1 2/2 3/3\nv 0 0 1\nv 1 0 1\nv 0 1 1\nusemtl lost\nf 4 5 6\n";
  MeshFileStats st;
  const Scene s = LoadMeshFile(dir.Write("m.obj", obj), {}, &st);
  EXPECT_EQ(st.texturesResolved, 1u);
  EXPECT_EQ(st.texturesMissing, 1u);
  ASSERT_EQ(s.textures.size(), 1u);
  EXPECT_EQ(s.textures[0].Width(), 2);
  EXPECT_EQ(s.textures[0].levels.size(), 2u);  // 2x2 and 1x1
  EXPECT_EQ(s.textures[0].levels[0].texels[0], 0xFF00FF00u);
  const Material* shiny = nullptr;
  const Material* lost = nullptr;
  for (const Material& mat : s.materials) {
    if (mat.name == "shiny") shiny = &mat;
    if (mat.name == "lost") lost = &mat;
  }
  ASSERT_NE(shiny, nullptr);
  ASSERT_NE(lost, nullptr);
  EXPECT_EQ(shiny->diffuseTexture, 0);
  EXPECT_EQ(lost->diffuseTexture, -1);
  EXPECT_FLOAT_EQ(shiny->diffuse.r, 0.25f);
  EXPECT_FLOAT_EQ(shiny->diffuse.g, 0.5f);
  EXPECT_FLOAT_EQ(shiny->diffuse.b, 0.75f);
  EXPECT_FLOAT_EQ(shiny->diffuse.a, 0.5f);
  EXPECT_TRUE(shiny->transparent);
  EXPECT_FALSE(lost->transparent);
  EXPECT_FLOAT_EQ(shiny->ambient.b, 0.3f);
  EXPECT_FLOAT_EQ(shiny->specular.r, 1.0f);
  EXPECT_FLOAT_EQ(shiny->emissive.g, 0.5f);
  EXPECT_FLOAT_EQ(shiny->power, 32.0f);
  // Shininess 0 means no highlight: the specular goes black (D3D would light N.H^0 = 1).
  EXPECT_EQ(lost->power, 0.0f);
  EXPECT_EQ(lost->specular.r, 0.0f);
  // The textured mesh: file v = 1 (the image's top) becomes v' = 0 (gimbal's top row).
  bool checked = false;
  for (const Mesh& m : s.meshes) {
    if (m.ranges[0].material < 0 || &s.materials[size_t(m.ranges[0].material)] != shiny) continue;
    ASSERT_EQ(m.uv0.size(), m.positions.size());
    for (size_t i = 0; i < m.positions.size(); ++i) {
      if (m.positions[i] == point3(0, 0, 0)) {
        EXPECT_FLOAT_EQ(m.uv0[i].u, 0.0f);
        EXPECT_FLOAT_EQ(m.uv0[i].v, 0.0f);
        checked = true;
      }
      if (m.positions[i] == point3(0, 1, 0)) {
        EXPECT_FLOAT_EQ(m.uv0[i].v, 1.0f);
      }
    }
  }
  EXPECT_TRUE(checked);
}

// Expected values below were counted independently of Assimp by tests/oracles/mesh_counts.py
// (the test oracles.mesh_counts runs it with --check):
//   bunny.obj: grep -c '^v ' = 34,835 and grep -c '^f ' = 69,666, every face a triangle
//     (awk over the field count), no vn or vt lines; a Python pass found all 34,835 positions
//     referenced, distinct and no degenerate face.
//   3DS files, walked chunk by chunk in Python (0x4D4D > 0x3D3D > 0x4000 > 0x4100 > 0x4110
//   vertex list, 0x4120 face list, 0xAFFF materials, 0xA300 texture names):
//     file               objects  0x4110 verts  0x4120 faces  distinct referenced positions
//     asteroid-high.3ds  1        24,002        48,000        24,002
//     asteroid-low.3ds   1           262           480           242
//     cat.3ds            1         7,340        14,348         7,340
//     cube.3ds           1            20            12             8
//     horse.3ds          1         3,582         7,172         3,582
//   cube.3ds has one material whose diffuse texture is named "crate-base.b" (truncated, not
//   beside the model): one missing texture. No NaN coordinates in any file.
TEST(MeshFile, BunnyCountsMatchIndependentCount) {
  REQUIRE_DATA();
  MeshFileStats st;
  const Scene s = LoadMeshFile(kModels + "bunny.obj", {}, &st);
  EXPECT_EQ(st.triangles, 69666u);
  EXPECT_EQ(s.TriangleCount(), 69666u);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(DistinctPositions(s.meshes[0]), 34835u);
  EXPECT_GE(s.meshes[0].positions.size(), 34835u);  // creases may split a few
  EXPECT_TRUE(st.normalsGenerated);
  EXPECT_EQ(s.meshes[0].normals.size(), s.meshes[0].positions.size());
  EXPECT_EQ(st.texturesMissing, 0u);
  // Real-data winding: the bunny is nearly closed (small holes in its base), so the signed
  // volume enclosed by gimbal's front faces, taken about its box centre, is positive only when
  // they face outward.
  const Mesh& m = s.meshes[0];
  const aabb3 box = m.Bounds();
  const point3 centre = (box.min + box.max) * 0.5f;
  double volume = 0;
  for (size_t t = 0; t < m.TriangleCount(); ++t) {
    const point3 a = m.positions[m.indices[3 * t]] - centre;
    const point3 b = m.positions[m.indices[3 * t + 1]] - centre;
    const point3 c = m.positions[m.indices[3 * t + 2]] - centre;
    volume += double(a * ((b - a) ^ (c - a)));
  }
  EXPECT_GT(volume, 0.0);
}

struct ThreeDsCase {
  const char* file;
  size_t triangles, distinctPositions;
};

TEST(MeshFile, ThreeDsCountsMatchChunkWalk) {
  REQUIRE_DATA();
  for (const ThreeDsCase& c :
       {ThreeDsCase{"asteroid-high.3ds", 48000, 24002}, ThreeDsCase{"asteroid-low.3ds", 480, 242},
        ThreeDsCase{"cat.3ds", 14348, 7340}, ThreeDsCase{"cube.3ds", 12, 8},
        ThreeDsCase{"horse.3ds", 7172, 3582}}) {
    SCOPED_TRACE(c.file);
    MeshFileStats st;
    const Scene s = LoadMeshFile(kModels + c.file, {}, &st);
    EXPECT_EQ(st.triangles, c.triangles);
    EXPECT_EQ(s.TriangleCount(), c.triangles);
    std::set<std::tuple<float, float, float>> distinct;
    for (const Mesh& m : s.meshes) {
      for (const point3& p : m.positions) distinct.insert({p.x, p.y, p.z});
      EXPECT_EQ(m.normals.size(), m.positions.size());
    }
    EXPECT_EQ(distinct.size(), c.distinctPositions);
    // The file's own normals (3DS smoothing groups, converted by Assimp) must agree with the
    // converted winding: gimbal's front normal plane3(a, b, c) on the same side.
    size_t agree = 0, total = 0;
    for (const Mesh& m : s.meshes) {
      for (size_t t = 0; t < m.TriangleCount(); ++t) {
        const uint32_t* i = &m.indices[3 * t];
        const plane3 pl(m.positions[i[0]], m.positions[i[1]], m.positions[i[2]]);
        if (!pl.IsValid()) continue;
        ++total;
        agree += pl.n * (m.normals[i[0]] + m.normals[i[1]] + m.normals[i[2]]) > 0.0f;
      }
    }
    EXPECT_GT(double(agree), 0.99 * double(total));
  }
  MeshFileStats st;
  (void)LoadMeshFile(kModels + "cube.3ds", {}, &st);
  EXPECT_EQ(st.texturesResolved, 0u);
  EXPECT_EQ(st.texturesMissing, 1u);
}

TEST(MeshFile, MissingFile) { ExpectLoadError("/nonexistent/gimbal/model.obj", "cannot open"); }

TEST(MeshFile, ObjFaceIndexOutOfRange) {
  TempDir dir("bad_index");
  ExpectLoadError(dir.Write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"), "out of range");
}

TEST(MeshFile, ObjNanCoordinate) {
  TempDir dir("nan");
  ExpectLoadError(dir.Write("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"), "NaN");
  ExpectLoadError(dir.Write("inf.obj", "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n"), "infinite");
}

TEST(MeshFile, ObjGarbage) {
  TempDir dir("garbage");
  std::string junk;
  for (int i = 0; i < 200; ++i) junk += "%$#@ !! garbage ~~ " + std::to_string(i * 7919) + "\n";
  ExpectLoadError(dir.Write("junk.obj", junk));
}

TEST(MeshFile, TruncatedBinaryPly) {
  TempDir dir("ply");
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
      "property float y\nproperty float z\nelement face 50\n"
      "property list uchar int vertex_indices\nend_header\n";
  ply += std::string(40, '\0');  // 100 vertices need 1,200 bytes
  ExpectLoadError(dir.Write("cut.ply", ply));
}

TEST(MeshFile, RefusesFilesOverOneGiB) {
  TempDir dir("huge");
  const std::string p = dir.Write("huge.obj", "v 0 0 0\n");
  std::filesystem::resize_file(p, (uintmax_t(1) << 30) + 1);  // sparse: no disk used
  ExpectLoadError(p, "1 GiB");
}

// A triangle as its three positions, turned so that the smallest comes first (same winding).
using Corner = std::tuple<float, float, float>;
using Tri = std::array<Corner, 3>;
Tri Canonical(const point3& a, const point3& b, const point3& c) {
  Tri t = {Corner{a.x, a.y, a.z}, Corner{b.x, b.y, b.z}, Corner{c.x, c.y, c.z}};
  while (!(t[0] <= t[1] && t[0] <= t[2])) t = {t[1], t[2], t[0]};
  return t;
}
std::map<Tri, int> Triangles(const Scene& scene) {
  std::map<Tri, int> out;
  for (const Instance& inst : scene.instances) {
    const Mesh& m = scene.meshes[size_t(inst.mesh)];
    for (size_t i = 0; i + 2 < m.indices.size(); i += 3)
      ++out[Canonical(m.positions[m.indices[i]] * inst.world,
                      m.positions[m.indices[i + 1]] * inst.world,
                      m.positions[m.indices[i + 2]] * inst.world)];
  }
  return out;
}

TEST(MeshFile, WrittenFilesReadBackTheSameTriangles) {
  TempDir dir("write");
  Mesh sphere = Sphere(1.25f, 17, 9);  // with normals; odd counts, coordinates of every kind
  Mesh box = Box({0.5f, 1.5f, 2.5f});
  box.normals.clear();
  for (const Mesh* m : {&sphere, &box}) {
    Scene original;
    original.meshes.push_back(*m);
    original.instances.push_back({0, matrix4::Identity});
    for (const char* name : {"out.obj", "OUT.PLY"}) {
      const std::string path = dir.Path(name);
      WriteMeshFile(path, *m);
      const Scene back = LoadMeshFile(path);
      // The same positions to the bit and the same windings (outward, as written).
      EXPECT_EQ(Triangles(back), Triangles(original)) << name;
      if (!m->normals.empty()) {
        // Normals come back too (the reader keeps the file's): each is radial.
        for (const Mesh& b : back.meshes)
          for (size_t i = 0; i < b.positions.size(); ++i)
            EXPECT_GT(b.normals[i] * b.positions[i].Normalized(), 0.999f) << name;
      }
    }
  }
}

TEST(MeshFile, WritingRefusesOtherExtensionsAndBadIndices) {
  TempDir dir("write_bad");
  const Mesh box = Box({1, 1, 1});
  EXPECT_THROW(WriteMeshFile(dir.Path("out.stl"), box), LoadError);
  Mesh bad = box;
  bad.indices[4] = 99;
  try {
    WriteMeshFile(dir.Path("bad.obj"), bad);
    ADD_FAILURE() << "no LoadError";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("index 99 is out of range"), std::string::npos);
  }
  EXPECT_THROW(WriteMeshFile("/nonexistent/gimbal/out.ply", box), LoadError);
}

}  // namespace
}  // namespace gimbal
