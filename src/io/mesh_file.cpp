// Mesh file reader through Assimp; see mesh_file.hpp for the frame, winding, UV and normal rules.
#include "gimbal/io/mesh_file.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <string>
#include <system_error>
#include <tuple>
#include <utility>
#include <vector>

#include <assimp/importerdesc.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "gimbal/core/error.hpp"
#include "gimbal/io/image.hpp"

namespace gimbal {
namespace {

constexpr uintmax_t kMaxFileBytes = uintmax_t(1) << 30;  // 1 GiB
constexpr int kMaxTextureSide = 16384;

std::string Lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool Finite(const aiVector3D& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// Right-handed Assimp point or direction to gimbal's left-handed frame: z negated.
point3 ToGimbal(const aiVector3D& v) { return {float(v.x), float(v.y), -float(v.z)}; }

// aiMatrix4x4 is row-major for column vectors (translation in a4, b4, c4): its transpose is the
// row-vector matrix; S * M * S with S = diag(1, 1, -1, 1) negates the entries whose row or
// column (but not both) is z.
matrix4 ToGimbal(const aiMatrix4x4& m) {
  matrix4 r(m.a1, m.b1, m.c1, m.d1,  //
            m.a2, m.b2, m.c2, m.d2,  //
            m.a3, m.b3, m.c3, m.d3,  //
            m.a4, m.b4, m.c4, m.d4);
  for (int i = 0; i < 4; ++i) {
    if (i != 2) {
      r(i, 2) = -r(i, 2);
      r(2, i) = -r(2, i);
    }
  }
  return r;
}

color4 ToColor(const aiColor4D& c) { return {float(c.r), float(c.g), float(c.b), float(c.a)}; }

// Textures resolved so far, keyed by the reference as the file spells it.
struct TextureCache {
  std::map<std::string, int> byReference;
  size_t resolved = 0, missing = 0;
};

// The file a texture reference names: as given relative to the model's folder, then its base
// name in that folder, in any letter case (3DS files often name "CRATE.JPG" for crate.jpg).
std::filesystem::path FindTextureFile(const std::filesystem::path& folder, std::string ref) {
  std::replace(ref.begin(), ref.end(), '\\', '/');
  std::error_code ec;
  const std::filesystem::path given(ref);
  for (const auto& candidate : {folder / given, folder / given.filename()}) {
    if (std::filesystem::is_regular_file(candidate, ec)) return candidate;
  }
  const std::string want = Lower(given.filename().string());
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    if (entry.is_regular_file(ec) && Lower(entry.path().filename().string()) == want) {
      return entry.path();
    }
  }
  return {};
}

Image DecodeEmbedded(const std::string& name, const aiTexture& t) {
  if (t.mHeight == 0) {  // compressed (PNG, JPEG ...): mWidth is the byte count
    return DecodeImage(name, reinterpret_cast<const uint8_t*>(t.pcData), t.mWidth, kMaxTextureSide);
  }
  if (t.mWidth > unsigned(kMaxTextureSide) || t.mHeight > unsigned(kMaxTextureSide)) {
    throw LoadError(name, "embedded texture too large");
  }
  Image img(int(t.mWidth), int(t.mHeight));
  for (size_t i = 0; i < img.pixels.size(); ++i) {
    const aiTexel& x = t.pcData[i];
    img.pixels[i] = uint32_t(x.r) | uint32_t(x.g) << 8 | uint32_t(x.b) << 16 | uint32_t(x.a) << 24;
  }
  return img;
}

// Index into scene.textures, or -1 when the texture cannot be found or decoded (counted).
int ResolveTexture(const aiScene& ai, const std::filesystem::path& folder, const std::string& ref,
                   Scene& scene, TextureCache& cache) {
  if (const auto it = cache.byReference.find(ref); it != cache.byReference.end()) {
    return it->second;
  }
  int index = -1;
  try {
    Image img;
    if (const aiTexture* embedded = ai.GetEmbeddedTexture(ref.c_str())) {
      img = DecodeEmbedded(ref, *embedded);
    } else if (const auto file = FindTextureFile(folder, ref); !file.empty()) {
      img = ReadImage(file.string());
    }
    if (img.width > 0 && img.height > 0) {
      Texture tex;
      tex.name = ref;
      tex.levels.push_back({img.width, img.height, std::move(img.pixels)});
      tex.BuildMips();
      index = int(scene.textures.size());
      scene.textures.push_back(std::move(tex));
    }
  } catch (const LoadError&) {
    index = -1;  // an undecodable texture counts as missing: the model still loads
  }
  ++(index >= 0 ? cache.resolved : cache.missing);
  cache.byReference.emplace(ref, index);
  return index;
}

Material ConvertMaterial(const aiScene& ai, const aiMaterial& m,
                         const std::filesystem::path& folder, Scene& scene, TextureCache& cache) {
  Material out;
  aiString name;
  if (m.Get(AI_MATKEY_NAME, name) == AI_SUCCESS) out.name = name.C_Str();
  aiColor4D c;
  if (m.Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) out.diffuse = ToColor(c);
  if (m.Get(AI_MATKEY_COLOR_AMBIENT, c) == AI_SUCCESS) out.ambient = ToColor(c);
  if (m.Get(AI_MATKEY_COLOR_SPECULAR, c) == AI_SUCCESS) out.specular = ToColor(c);
  if (m.Get(AI_MATKEY_COLOR_EMISSIVE, c) == AI_SUCCESS) out.emissive = ToColor(c);
  // D3D materials carry alpha in diffuse only; the others stay opaque.
  out.ambient.a = out.specular.a = out.emissive.a = 1.0f;
  ai_real v = 0;
  if (m.Get(AI_MATKEY_SHININESS, v) == AI_SUCCESS && std::isfinite(v)) {
    out.power = std::max(0.0f, float(v));
  }
  if (m.Get(AI_MATKEY_SHININESS_STRENGTH, v) == AI_SUCCESS && std::isfinite(v) && v >= 0) {
    const float k = float(v);
    out.specular = color4(out.specular.r * k, out.specular.g * k, out.specular.b * k, 1.0f);
  }
  if (out.power <= 0.0f) out.specular = color4(0.0f, 0.0f, 0.0f, 1.0f);
  if (m.Get(AI_MATKEY_OPACITY, v) == AI_SUCCESS && std::isfinite(v)) {
    out.diffuse.a = std::clamp(float(v), 0.0f, 1.0f);
  }
  out.transparent = out.diffuse.a < 1.0f;
  aiString tex;
  if (m.GetTextureCount(aiTextureType_DIFFUSE) > 0 &&
      m.GetTexture(aiTextureType_DIFFUSE, 0, &tex) == AI_SUCCESS && tex.length > 0) {
    out.diffuseTexture = ResolveTexture(ai, folder, tex.C_Str(), scene, cache);
  }
  return out;
}

// One aiMesh of triangles to a gimbal Mesh; throws on bad data.
Mesh ConvertMesh(const std::string& path, const aiMesh& am, unsigned meshIndex,
                 unsigned materialCount) {
  Mesh out;
  out.name = am.mName.length > 0 ? am.mName.C_Str() : "mesh" + std::to_string(meshIndex);
  const std::string where = "mesh " + std::to_string(meshIndex) + " (" + out.name + ")";
  const unsigned n = am.mNumVertices;
  if (am.mVertices == nullptr || n == 0) throw LoadError(path, where + " has no vertices");
  out.positions.reserve(n);
  for (unsigned i = 0; i < n; ++i) {
    if (!Finite(am.mVertices[i])) {
      throw LoadError(
          path, where + ": vertex " + std::to_string(i) + " has a NaN or infinite coordinate");
    }
    out.positions.push_back(ToGimbal(am.mVertices[i]));
  }
  if (am.mNormals != nullptr) {
    out.normals.reserve(n);
    for (unsigned i = 0; i < n; ++i) {
      // A non-finite normal would poison lighting; zero marks it unusable instead.
      out.normals.push_back(Finite(am.mNormals[i]) ? ToGimbal(am.mNormals[i]) : point3::Zero);
    }
  }
  std::vector<uv2>* uvSets[2] = {&out.uv0, &out.uv1};
  for (unsigned set = 0; set < 2; ++set) {
    const aiVector3D* uv = am.mTextureCoords[set];
    if (uv == nullptr) continue;
    uvSets[set]->reserve(n);
    for (unsigned i = 0; i < n; ++i) {
      uvSets[set]->push_back({float(uv[i].x), 1.0f - float(uv[i].y)});  // top row first
    }
  }
  if (am.mColors[0] != nullptr) {
    out.colors.reserve(n);
    for (unsigned i = 0; i < n; ++i) out.colors.push_back(ToColor(am.mColors[0][i]));
  }
  out.indices.reserve(size_t(am.mNumFaces) * 3);
  for (unsigned f = 0; f < am.mNumFaces; ++f) {
    const aiFace& face = am.mFaces[f];
    if (face.mNumIndices != 3) continue;  // SortByPType leaves none; checked, not assumed
    for (unsigned k = 0; k < 3; ++k) {
      if (face.mIndices[k] >= n) {
        throw LoadError(path, where + ": face " + std::to_string(f) + " index " +
                                  std::to_string(face.mIndices[k]) + " out of range (" +
                                  std::to_string(n) + " vertices)");
      }
    }
    // Reversed order: see the winding note in mesh_file.hpp.
    out.indices.insert(out.indices.end(), {face.mIndices[0], face.mIndices[2], face.mIndices[1]});
  }
  if (am.mMaterialIndex >= materialCount) {
    throw LoadError(path,
                    where + ": material " + std::to_string(am.mMaterialIndex) + " out of range");
  }
  out.ranges.push_back({0, uint32_t(out.indices.size()), int(am.mMaterialIndex)});
  return out;
}

void AddInstances(const std::string& path, const aiNode& node, const aiMatrix4x4& parent,
                  const std::vector<int>& meshMap, Scene& scene, int depth) {
  if (depth > 1024) throw LoadError(path, "node hierarchy deeper than 1024 levels");
  const aiMatrix4x4 global = parent * node.mTransformation;  // column vectors: parent last
  const matrix4 world = ToGimbal(global);
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(world.Data()[i])) {
      throw LoadError(
          path, std::string("node '") + node.mName.C_Str() + "' has a NaN or infinite transform");
    }
  }
  for (unsigned i = 0; i < node.mNumMeshes; ++i) {
    const unsigned m = node.mMeshes[i];
    if (m >= meshMap.size()) {
      throw LoadError(path, std::string("node '") + node.mName.C_Str() + "' names mesh " +
                                std::to_string(m) + " out of range");
    }
    if (meshMap[m] >= 0) scene.instances.push_back({meshMap[m], world});
  }
  for (unsigned i = 0; i < node.mNumChildren; ++i) {
    if (node.mChildren[i] != nullptr) {
      AddInstances(path, *node.mChildren[i], global, meshMap, scene, depth + 1);
    }
  }
}

std::string FormatName(const Assimp::Importer& importer, const std::string& path) {
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  if (ext.size() > 1) {
    const size_t index = importer.GetImporterIndex(ext.c_str());
    if (index != size_t(-1)) {
      if (const aiImporterDesc* desc = importer.GetImporterInfo(index)) return desc->mName;
    }
  }
  return ext.empty() ? "unknown" : ext.substr(1);
}

// The crease-angle normal generator LoadMeshFile uses: replaces `mesh`'s normals (splitting
// vertices where faces meet at more than the crease angle) and keeps positions, UVs and colours
// in step. Triangles are clockwise-front (gimbal's frame).
void GenerateCreaseNormals(Mesh& mesh, float creaseAngleDegrees) {
  const size_t triCount = mesh.indices.size() / 3;
  const float cosCrease =
      std::cos(std::clamp(creaseAngleDegrees, 0.0f, 180.0f) * std::numbers::pi_v<float> / 180.0f);
  // Unit face normals, clockwise front: (b - a) ^ (c - a). Degenerate faces get zero.
  std::vector<point3> faceN(triCount);
  for (size_t t = 0; t < triCount; ++t) {
    const point3& a = mesh.positions[mesh.indices[3 * t]];
    const point3& b = mesh.positions[mesh.indices[3 * t + 1]];
    const point3& c = mesh.positions[mesh.indices[3 * t + 2]];
    const point3 n = (b - a) ^ (c - a);
    faceN[t] = n.MagSquared() > 0.0f ? n.Normalized() : point3::Zero;
  }
  // Corners grouped by position, not by vertex index: vertices split for UV seams still
  // smooth across the seam.
  std::vector<uint32_t> posId(mesh.positions.size());
  {
    std::map<std::tuple<float, float, float>, uint32_t> ids;
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      const point3& p = mesh.positions[i];
      posId[i] = ids.try_emplace({p.x, p.y, p.z}, uint32_t(ids.size())).first->second;
    }
  }
  // CSR list of corners (3 * triangle + k) per position id.
  const size_t idCount = posId.empty() ? 0 : *std::max_element(posId.begin(), posId.end()) + 1;
  std::vector<uint32_t> start(idCount + 1, 0), corners(mesh.indices.size());
  for (uint32_t idx : mesh.indices) ++start[posId[idx] + 1];
  for (size_t i = 0; i < idCount; ++i) start[i + 1] += start[i];
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t c = 0; c < mesh.indices.size(); ++c) {
      corners[fill[posId[mesh.indices[c]]]++] = uint32_t(c);
    }
  }
  // The angle of triangle t at its corner k weights its normal (angle-weighted normals).
  auto cornerAngle = [&](size_t c) {
    const size_t t = c / 3, k = c % 3;
    const point3& p = mesh.positions[mesh.indices[3 * t + k]];
    const point3 e1 = mesh.positions[mesh.indices[3 * t + (k + 1) % 3]] - p;
    const point3 e2 = mesh.positions[mesh.indices[3 * t + (k + 2) % 3]] - p;
    const float l = std::sqrt(e1.MagSquared() * e2.MagSquared());
    return l > 0.0f ? std::acos(std::clamp((e1 * e2) / l, -1.0f, 1.0f)) : 0.0f;
  };
  // New vertices: one per (old vertex, normal) pair; identical sums share a vertex.
  Mesh out;
  out.name = mesh.name;
  out.ranges = mesh.ranges;
  out.indices.resize(mesh.indices.size());
  std::map<std::tuple<uint32_t, float, float, float>, uint32_t> made;
  for (size_t c = 0; c < mesh.indices.size(); ++c) {
    const uint32_t old = mesh.indices[c];
    const point3& own = faceN[c / 3];
    point3 sum = point3::Zero, all = point3::Zero;
    for (uint32_t j = start[posId[old]]; j < start[posId[old] + 1]; ++j) {
      const size_t other = corners[j];
      const point3 contrib = faceN[other / 3] * cornerAngle(other);
      all += contrib;
      if (own * faceN[other / 3] >= cosCrease) sum += contrib;
    }
    // A degenerate face has no direction of its own: it takes the smooth average around it.
    if (sum.MagSquared() == 0.0f) sum = all;
    const point3 n = sum.MagSquared() > 0.0f ? sum.Normalized() : point3::UnitY;
    const auto [it, added] = made.try_emplace({old, n.x, n.y, n.z}, uint32_t(out.positions.size()));
    if (added) {
      out.positions.push_back(mesh.positions[old]);
      out.normals.push_back(n);
      if (!mesh.uv0.empty()) out.uv0.push_back(mesh.uv0[old]);
      if (!mesh.uv1.empty()) out.uv1.push_back(mesh.uv1[old]);
      if (!mesh.colors.empty()) out.colors.push_back(mesh.colors[old]);
    }
    out.indices[c] = it->second;
  }
  mesh = std::move(out);
}

}  // namespace

bool IsMeshFileExtension(const std::string& path) {
  static const std::array<const char*, 9> kExtensions = {".obj", ".ply", ".3ds", ".gltf", ".glb",
                                                         ".fbx", ".stl", ".dae", ".off"};
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  return std::any_of(kExtensions.begin(), kExtensions.end(),
                     [&](const char* e) { return ext == e; });
}

Scene LoadMeshFile(const std::string& path, const MeshFileOptions& options, MeshFileStats* stats) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw LoadError(path, "cannot open file");
  const uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (ec) throw LoadError(path, "cannot read file size: " + ec.message());
  if (bytes > kMaxFileBytes) {
    throw LoadError(path, "file is " + std::to_string(bytes) + " bytes, over the 1 GiB limit");
  }

  Assimp::Importer importer;
  // Keep point and line meshes (split off by SortByPType) so they can be counted, then skipped.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, 0);
  const aiScene* ai =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_SortByPType | aiProcess_ValidateDataStructure);
  if (ai == nullptr) {
    const std::string msg = importer.GetErrorString();
    throw LoadError(path, "Assimp cannot read it: " + (msg.empty() ? "unknown error" : msg));
  }
  if ((ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0 || ai->mRootNode == nullptr) {
    throw LoadError(path, "no triangles (incomplete scene)");
  }

  Scene scene;
  MeshFileStats st;
  st.format = FormatName(importer, path);
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();

  TextureCache cache;
  for (unsigned i = 0; i < ai->mNumMaterials; ++i) {
    if (ai->mMaterials[i] == nullptr)
      throw LoadError(path, "material " + std::to_string(i) + " missing");
    scene.materials.push_back(
        ConvertMaterial(*ai, *ai->mMaterials[i], folder.empty() ? "." : folder, scene, cache));
  }
  if (scene.materials.empty()) scene.materials.push_back(Material{});

  std::vector<int> meshMap(ai->mNumMeshes, -1);
  for (unsigned i = 0; i < ai->mNumMeshes; ++i) {
    const aiMesh* am = ai->mMeshes[i];
    if (am == nullptr) throw LoadError(path, "mesh " + std::to_string(i) + " missing");
    if ((am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0) {
      st.pointsAndLinesDropped += am->mNumFaces;
      continue;
    }
    Mesh mesh = ConvertMesh(path, *am, i, unsigned(scene.materials.size()));
    if (mesh.indices.empty()) continue;
    if (mesh.normals.empty() && options.generateNormals) {
      GenerateCreaseNormals(mesh, options.creaseAngleDegrees);
      st.normalsGenerated = true;
    }
    meshMap[i] = int(scene.meshes.size());
    st.vertices += mesh.positions.size();
    st.triangles += mesh.TriangleCount();
    scene.meshes.push_back(std::move(mesh));
  }
  if (scene.meshes.empty()) throw LoadError(path, "no triangles");

  AddInstances(path, *ai->mRootNode, aiMatrix4x4(), meshMap, scene, 0);
  if (scene.instances.empty()) throw LoadError(path, "no triangles (no node references a mesh)");

  st.meshes = scene.meshes.size();
  st.materials = scene.materials.size();
  st.texturesResolved = cache.resolved;
  st.texturesMissing = cache.missing;
  if (stats != nullptr) *stats = std::move(st);
  return scene;
}

namespace {

// Little-endian bytes of 32-bit values, whatever the host's order.
void PutU32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(char((v >> (8 * i)) & 0xFFu));
}
void PutF32(std::string& out, float f) {
  uint32_t v;
  std::memcpy(&v, &f, 4);
  PutU32(out, v);
}

// The file frame: z negated (mesh_file.hpp).
point3 ToFile(const point3& p) { return {p.x, p.y, -p.z}; }

std::string Obj(const Mesh& mesh) {
  std::string out = "# written by gimbal\n";
  char line[128];
  const auto put = [&](const char* tag, const point3& p) {
    std::snprintf(line, sizeof line, "%s %.9g %.9g %.9g\n", tag, double(p.x), double(p.y),
                  double(p.z));
    out += line;
  };
  for (const point3& p : mesh.positions) put("v", ToFile(p));
  const bool normals = mesh.normals.size() == mesh.positions.size() && !mesh.normals.empty();
  if (normals)
    for (const point3& n : mesh.normals) put("vn", ToFile(n));
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const unsigned long a = mesh.indices[t] + 1ul, b = mesh.indices[t + 2] + 1ul,
                        c = mesh.indices[t + 1] + 1ul;
    if (normals)
      std::snprintf(line, sizeof line, "f %lu//%lu %lu//%lu %lu//%lu\n", a, a, b, b, c, c);
    else
      std::snprintf(line, sizeof line, "f %lu %lu %lu\n", a, b, c);
    out += line;
  }
  return out;
}

std::string Ply(const Mesh& mesh) {
  const bool normals = mesh.normals.size() == mesh.positions.size() && !mesh.normals.empty();
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by gimbal\n";
  out += "element vertex " + std::to_string(mesh.positions.size()) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  out += "element face " + std::to_string(mesh.indices.size() / 3) + "\n";
  out += "property list uchar int vertex_indices\nend_header\n";
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const point3 p = ToFile(mesh.positions[i]);
    PutF32(out, p.x);
    PutF32(out, p.y);
    PutF32(out, p.z);
    if (normals) {
      const point3 n = ToFile(mesh.normals[i]);
      PutF32(out, n.x);
      PutF32(out, n.y);
      PutF32(out, n.z);
    }
  }
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    out.push_back(char(3));
    PutU32(out, mesh.indices[t]);
    PutU32(out, mesh.indices[t + 2]);
    PutU32(out, mesh.indices[t + 1]);
  }
  return out;
}

}  // namespace

void WriteMeshFile(const std::string& path, const Mesh& mesh) {
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  if (ext != ".obj" && ext != ".ply")
    throw LoadError(path, "cannot write '" + ext + "' files: the extension must be .obj or .ply");
  for (const uint32_t i : mesh.indices)
    if (i >= mesh.positions.size())
      throw LoadError(path, "index " + std::to_string(i) + " is out of range of the " +
                                std::to_string(mesh.positions.size()) + " vertices");
  if (mesh.indices.size() % 3 != 0 || mesh.indices.size() / 3 > uint64_t(INT32_MAX))
    throw LoadError(path, "the index count is not a whole number of triangles");
  const std::string bytes = ext == ".obj" ? Obj(mesh) : Ply(mesh);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw LoadError(path, "cannot open for writing");
  out.write(bytes.data(), std::streamsize(bytes.size()));
  out.close();
  if (!out) throw LoadError(path, "cannot write the file");
}

}  // namespace gimbal
