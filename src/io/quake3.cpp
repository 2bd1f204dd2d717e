// Quake III BSP (IBSP 46) reader; see quake3.hpp for the frame, winding and mesh layout.
#include "gimbal/io/quake3.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <unordered_map>
#include <utility>

#include "gimbal/core/error.hpp"
#include "gimbal/io/image.hpp"
#include "gimbal/io/q3_shader.hpp"
#include "gimbal/shade/cube_map.hpp"
#include "gimbal/shade/texture_sampler.hpp"
#include "pk3.hpp"

namespace gimbal {
namespace {

constexpr size_t kHeaderBytes = 8 + 17 * 8;
constexpr int kMaxPatchSize = 65;
constexpr int64_t kMaxBrushSides = 1024;
constexpr int kMaxImageSide = 8192;
// Decoded texels (with mip chains) a level may hold; textures beyond it count as missing.
constexpr size_t kMaxTextureBytes = size_t{1} << 30;
constexpr size_t kLightmapSide = 128;
constexpr size_t kLightmapBytes = kLightmapSide * kLightmapSide * 3;

enum Lump {
  kEntities = 0,
  kTextures = 1,
  kPlanes = 2,
  kNodes = 3,
  kLeafs = 4,
  kLeafFaces = 5,
  kLeafBrushes = 6,
  kModels = 7,
  kBrushes = 8,
  kBrushSides = 9,
  kVertexes = 10,
  kMeshVerts = 11,
  kEffects = 12,
  kFaces = 13,
  kLightmaps = 14,
  kLightVols = 15,
  kVisData = 16
};
constexpr std::array<const char*, 17> kLumpNames = {
    "entities",    "textures", "planes",    "nodes",      "leafs",    "leaffaces",
    "leafbrushes", "models",   "brushes",   "brushsides", "vertexes", "meshverts",
    "effects",     "faces",    "lightmaps", "lightvols",  "visdata"};
// Record sizes; 1 for the free-form lumps (entities, visdata).
constexpr std::array<size_t, 17> kRecordBytes = {1, 72, 16, 36, 48,  4,     4, 40, 12,
                                                 8, 44, 4,  72, 104, 49152, 8, 1};

struct Vertex {
  point3 pos;
  uv2 st, lm;
  point3 normal;
  color4 color;
};

struct Face {
  int texture, effect, type, firstVertex, numVertices, firstMeshVert, numMeshVerts, lmIndex;
  point3 normal;
  int patchW, patchH;
};

// Quake (x, y, z), Z-up right-handed, to gimbal (x, z, y), Y-up left-handed.
point3 Convert(const point3& q) { return {q.x, q.z, q.y}; }

class Reader {
 public:
  Reader(std::string name, std::span<const uint8_t> bytes) : name_(std::move(name)), b_(bytes) {}

  [[noreturn]] void Fail(const std::string& what, uint64_t offset) const {
    throw LoadError::AtOffset(name_, what, offset);
  }
  int32_t I32(size_t at) const {
    uint32_t v;
    std::memcpy(&v, b_.data() + at, 4);  // callers checked the range; little-endian host
    return static_cast<int32_t>(v);
  }
  float F32(size_t at) const {
    float v;
    std::memcpy(&v, b_.data() + at, 4);
    return v;
  }
  float Finite(size_t at) const {
    const float v = F32(at);
    if (!std::isfinite(v)) Fail("non-finite vertex coordinate", at);
    return v;
  }

  float FiniteOrZero(size_t at) const {
    const float v = F32(at);
    return std::isfinite(v) ? v : 0.0f;
  }

  std::string name_;
  std::span<const uint8_t> b_;
};

struct LumpRange {
  size_t offset = 0, length = 0, count = 0;
};

// How one BSP texture name is drawn, from its shader (or, without one, from the compiler's
// surface flags and an image of that name: the game's implicit shader, lightmap * image).
//  - nodraw: surfaceparm nodraw, a fog volume (surfaceparm fog), a shader with no stage that is
//    not sky, or without a shader the nodraw flag or common/{caulk, clip, trigger, hint, ...};
//  - sky: surfaceparm sky (or the sky flag): a cube map around the eye (SkyCube: the farbox, or
//    the first stage's image on a dome), and for renderers without one its first stage with an
//    image, unlit, else the farbox's top image, else a dark blue;
//  - otherwise the first stage with an image (map, clampMap, animMap's first frame; not
//    $lightmap) is the texture, $whiteimage a white one; the first stage's blendFunc is the
//    surface's blend (a $lightmap stage first, or no blendFunc: opaque; later stages combine
//    with it, as lightmap * texture does); the texture stage's alphaFunc makes a cut-out (drawn
//    where alpha >= 1/2, for GT0 and LT128 too), its alphaGen const replaces the texels' alpha,
//    its rgbGen const tints it, its tcMod scales scale the texture coordinates (scrolls are at
//    time 0); cull none/twosided/disable make it two-sided. With a $lightmap stage the face's
//    lightmap lights it; without one it is unlit: tint (rgbGen const) or identityLight
//    (identity, vertex and the rest).
struct Surface {
  bool byShader = false, found = false;  // a shader defines it; it is resolved at all
  bool nodraw = false, sky = false, twoSided = false, lightmapped = true, cutOut = false;
  BlendMode blend = BlendMode::Opaque;
  std::string image;  // the image to load, without extension; "" for none
  bool clamp = false, white = false;
  std::optional<float> alpha;  // alphaGen const
  color3 tint{1.0f, 1.0f, 1.0f};
  float scaleU = 1.0f, scaleV = 1.0f;
  std::string farBox;  // a sky's skyParms farbox ("" for none)
};

class Loader {
 public:
  Loader(const std::string& name, std::span<const uint8_t> bytes, const Quake3Options& options,
         Quake3Stats& stats)
      : r_(name, bytes), options_(options), stats_(stats) {}

  // Archives searched for textures, in order (the map's own archive first).
  std::vector<std::unique_ptr<detail::Pk3>> archives;
  std::optional<std::filesystem::path> looseRoot;

  Scene Run() {
    budget_ = std::max<size_t>(r_.b_.size() * 16, size_t{1} << 20);
    ReadHeader();
    ReadVertices();
    ReadFaces();
    ReadEntities();
    ReadCollision();
    LoadShaders();
    BuildGeometry();
    BuildMaterials();
    return std::move(scene_);
  }

 private:
  void ReadHeader() {
    const auto& b = r_.b_;
    if (b.size() < 4 || std::memcmp(b.data(), "IBSP", 4) != 0)
      r_.Fail("not an IBSP file (bad magic)", 0);
    if (b.size() < kHeaderBytes) r_.Fail("truncated header", b.size());
    const int32_t version = r_.I32(4);
    if (version != 46) r_.Fail("unsupported BSP version " + std::to_string(version), 4);
    for (size_t i = 0; i < 17; ++i) {
      const size_t at = 8 + 8 * i;
      const int64_t offset = r_.I32(at), length = r_.I32(at + 4);
      const std::string lump = "lump " + std::to_string(i) + " (" + kLumpNames[i] + ")";
      if (offset < 0 || length < 0 || static_cast<uint64_t>(offset + length) > b.size())
        r_.Fail(lump + " lies outside the file", at);
      if (static_cast<size_t>(length) % kRecordBytes[i] != 0)
        r_.Fail(lump + " length " + std::to_string(length) + " is not a multiple of " +
                    std::to_string(kRecordBytes[i]),
                at + 4);
      lumps_[i] = {static_cast<size_t>(offset), static_cast<size_t>(length),
                   static_cast<size_t>(length) / kRecordBytes[i]};
    }
    const LumpRange& vis = lumps_[kVisData];
    if (vis.length > 0) {
      if (vis.length < 8) r_.Fail("visdata lump shorter than its header", vis.offset);
      const int64_t clusters = r_.I32(vis.offset), rowBytes = r_.I32(vis.offset + 4);
      if (clusters < 0 || rowBytes < 0 ||
          static_cast<uint64_t>(clusters) * static_cast<uint64_t>(rowBytes) > vis.length - 8)
        r_.Fail("visdata cluster rows exceed the lump", vis.offset);
    }
    // Texture names must be NUL-terminated within their 64 bytes.
    const LumpRange& tex = lumps_[kTextures];
    for (size_t i = 0; i < tex.count; ++i) {
      const size_t at = tex.offset + 72 * i;
      const auto* name = reinterpret_cast<const char*>(r_.b_.data() + at);
      const size_t len = strnlen(name, 64);
      if (len == 64) r_.Fail("texture name is not terminated", at);
      textureNames_.emplace_back(name, len);
      textureFlags_.push_back(static_cast<uint32_t>(r_.I32(at + 64)));
      textureContents_.push_back(static_cast<uint32_t>(r_.I32(at + 68)));
    }
  }

  void ReadVertices() {
    const LumpRange& l = lumps_[kVertexes];
    vertices_.reserve(l.count);
    for (size_t i = 0; i < l.count; ++i) {
      const size_t at = l.offset + 44 * i;
      Vertex v;
      v.pos = {r_.Finite(at), r_.Finite(at + 4), r_.Finite(at + 8)};
      // Real maps (ctf_gate1, oa_dm3, ...) hold NaN lightmap coordinates; texture coordinates
      // only misplace a texel, so non-finite ones become 0 instead of failing the level.
      v.st = {r_.FiniteOrZero(at + 12), r_.FiniteOrZero(at + 16)};
      v.lm = {r_.FiniteOrZero(at + 20), r_.FiniteOrZero(at + 24)};
      v.normal = {r_.Finite(at + 28), r_.Finite(at + 32), r_.Finite(at + 36)};
      const uint8_t* c = r_.b_.data() + at + 40;
      v.color = {c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f, c[3] / 255.0f};
      vertices_.push_back(v);
    }
    const LumpRange& m = lumps_[kMeshVerts];
    meshVerts_.reserve(m.count);
    for (size_t i = 0; i < m.count; ++i) meshVerts_.push_back(r_.I32(m.offset + 4 * i));
  }

  void ReadFaces() {
    const LumpRange& l = lumps_[kFaces];
    faces_.reserve(l.count);
    for (size_t i = 0; i < l.count; ++i) {
      const size_t at = l.offset + 104 * i;
      Face f;
      f.texture = r_.I32(at);
      f.effect = r_.I32(at + 4);
      f.type = r_.I32(at + 8);
      f.firstVertex = r_.I32(at + 12);
      f.numVertices = r_.I32(at + 16);
      f.firstMeshVert = r_.I32(at + 20);
      f.numMeshVerts = r_.I32(at + 24);
      f.lmIndex = r_.I32(at + 28);
      f.normal = {r_.F32(at + 84), r_.F32(at + 88), r_.F32(at + 92)};
      f.patchW = r_.I32(at + 96);
      f.patchH = r_.I32(at + 100);
      if (f.type >= 1 && f.type <= 3) ValidateFace(f, at);
      faces_.push_back(f);
    }
  }

  void ValidateFace(const Face& f, size_t at) const {
    if (f.texture < 0 || static_cast<size_t>(f.texture) >= textureNames_.size())
      r_.Fail("face texture index out of range", at);
    if (f.lmIndex >= 0 && static_cast<size_t>(f.lmIndex) >= lumps_[kLightmaps].count)
      r_.Fail("face lightmap index out of range", at + 28);
    if (!IsFinite(f.normal)) r_.Fail("non-finite face normal", at + 84);
    const int64_t first = f.firstVertex, count = f.numVertices;
    if (first < 0 || count < 0 || first + count > static_cast<int64_t>(vertices_.size()))
      r_.Fail("face vertex range out of bounds", at + 12);
    if (f.type == 2) {
      for (int k = 0; k < 2; ++k) {
        const int s = k == 0 ? f.patchW : f.patchH;
        if (s < 3 || s > kMaxPatchSize) r_.Fail("patch size out of range", at + 96 + 4 * k);
        if (s % 2 == 0) r_.Fail("patch size must be odd", at + 96 + 4 * k);
      }
      if (static_cast<int64_t>(f.patchW) * f.patchH > count)
        r_.Fail("patch control points exceed the face's vertices", at + 16);
      return;
    }
    const int64_t firstMv = f.firstMeshVert, countMv = f.numMeshVerts;
    if (firstMv < 0 || countMv < 0 || firstMv + countMv > static_cast<int64_t>(meshVerts_.size()))
      r_.Fail("face meshvert range out of bounds", at + 20);
    if (countMv % 3 != 0) r_.Fail("face meshvert count is not a multiple of 3", at + 24);
    for (int64_t k = 0; k < countMv; ++k) {
      const int32_t mv = meshVerts_[static_cast<size_t>(firstMv + k)];
      if (mv < 0 || mv >= count)
        r_.Fail("meshvert index out of range",
                lumps_[kMeshVerts].offset + 4 * static_cast<size_t>(firstMv + k));
    }
  }

  // Entities: { "key" "value" ... } blocks; // comments are skipped as Quake's parser does.
  void ReadEntities() {
    const LumpRange& l = lumps_[kEntities];
    const char* text = reinterpret_cast<const char*>(r_.b_.data() + l.offset);
    size_t n = l.length, i = 0;
    const size_t nul = strnlen(text, n);
    n = nul;  // the lump usually ends with a NUL
    auto skip = [&] {
      for (;;) {
        while (i < n && static_cast<unsigned char>(text[i]) <= ' ') ++i;
        if (i + 1 < n && text[i] == '/' && text[i + 1] == '/') {
          while (i < n && text[i] != '\n') ++i;
        } else {
          return;
        }
      }
    };
    auto quoted = [&]() -> std::string {
      if (i >= n || text[i] != '"') r_.Fail("entities: expected a quoted string", l.offset + i);
      const size_t start = ++i;
      while (i < n && text[i] != '"') ++i;
      if (i >= n) r_.Fail("entities: unterminated string", l.offset + start - 1);
      return std::string(text + start, text + i++);
    };
    for (;;) {
      skip();
      if (i >= n) break;
      if (text[i] != '{') r_.Fail("entities: expected '{'", l.offset + i);
      ++i;
      Entity e;
      for (;;) {
        skip();
        if (i >= n) r_.Fail("entities: missing '}'", l.offset + i);
        if (text[i] == '}') {
          ++i;
          break;
        }
        std::string key = quoted();
        skip();
        std::string value = quoted();
        e.fields[std::move(key)] = std::move(value);
      }
      const std::string* cls = e.Find("classname");
      ++stats_.entitiesByClass[cls ? *cls : std::string()];
      if (cls) AddEntityObject(*cls, e, l.offset + i);
      scene_.entities.push_back(std::move(e));
    }
  }

  // The collision world: planes, the node tree, leaves and their brush lists, and the world
  // model's brushes with their sides and contents. Every index is checked here, and every
  // node's children must come after it (as the compiler writes them), so the tree has no
  // cycles and a walk of it ends.
  void ReadCollision() {
    BrushWorld& w = scene_.collision;
    const LumpRange& pl = lumps_[kPlanes];
    w.planes.reserve(pl.count);
    for (size_t i = 0; i < pl.count; ++i) {
      const size_t at = pl.offset + 16 * i;
      const point3 n = {r_.F32(at), r_.F32(at + 4), r_.F32(at + 8)};
      const float dist = r_.F32(at + 12);
      if (!IsFinite(n) || !std::isfinite(dist)) r_.Fail("non-finite plane", at);
      const float len = n.Mag();
      if (!(std::fabs(len - 1.0f) < 1e-3f)) r_.Fail("plane normal is not of unit length", at);
      // Quake's n . p = dist becomes n . p + d = 0; the normal turns with the frame.
      w.planes.emplace_back(Convert(n) / len, -dist / len);
    }
    const LumpRange& nl = lumps_[kNodes];
    const LumpRange& ll = lumps_[kLeafs];
    w.nodes.reserve(nl.count);
    for (size_t i = 0; i < nl.count; ++i) {
      const size_t at = nl.offset + 36 * i;
      BrushNode node;
      const int32_t plane = r_.I32(at);
      if (plane < 0 || static_cast<size_t>(plane) >= w.planes.size())
        r_.Fail("node plane index out of range", at);
      node.plane = static_cast<uint32_t>(plane);
      for (int k = 0; k < 2; ++k) {
        const int32_t c = r_.I32(at + 4 + 4 * static_cast<size_t>(k));
        if (c >= 0) {
          if (static_cast<size_t>(c) <= i || static_cast<size_t>(c) >= nl.count)
            r_.Fail("node child index out of range (children follow their parent)", at + 4);
        } else if (static_cast<int64_t>(-(int64_t{c} + 1)) >= static_cast<int64_t>(ll.count)) {
          r_.Fail("node leaf index out of range", at + 4);
        }
        node.children[k] = c;
      }
      w.nodes.push_back(node);
    }
    const LumpRange& lb = lumps_[kLeafBrushes];
    std::vector<std::pair<size_t, size_t>> leafRanges;
    leafRanges.reserve(ll.count);
    for (size_t i = 0; i < ll.count; ++i) {
      const size_t at = ll.offset + 48 * i;
      const int64_t first = r_.I32(at + 40), count = r_.I32(at + 44);
      if (first < 0 || count < 0 || first + count > static_cast<int64_t>(lb.count))
        r_.Fail("leaf brush range out of bounds", at + 40);
      leafRanges.emplace_back(static_cast<size_t>(first), static_cast<size_t>(count));
    }
    // The world model (model 0) owns brushes [first, first + count); brush entities own the
    // rest and are left out, as are leaf brush entries naming them.
    const LumpRange& ml = lumps_[kModels];
    const LumpRange& bl = lumps_[kBrushes];
    const LumpRange& sl = lumps_[kBrushSides];
    int64_t worldFirst = 0, worldCount = 0;
    if (ml.count > 0) {
      worldFirst = r_.I32(ml.offset + 32);
      worldCount = r_.I32(ml.offset + 36);
      if (worldFirst < 0 || worldCount < 0 ||
          worldFirst + worldCount > static_cast<int64_t>(bl.count))
        r_.Fail("world model brush range out of bounds", ml.offset + 32);
    }
    w.brushes.reserve(static_cast<size_t>(worldCount));
    for (int64_t i = worldFirst; i < worldFirst + worldCount; ++i) {
      const size_t at = bl.offset + 12 * static_cast<size_t>(i);
      const int64_t first = r_.I32(at), count = r_.I32(at + 4), texture = r_.I32(at + 8);
      if (first < 0 || count < 0 || first + count > static_cast<int64_t>(sl.count))
        r_.Fail("brush side range out of bounds", at);
      if (texture < 0 || static_cast<size_t>(texture) >= textureContents_.size())
        r_.Fail("brush texture index out of range", at + 8);
      // Collision clips each side by every other: a bound keeps that quadratic cost small
      // (the map compiler allows a few hundred sides).
      if (count > kMaxBrushSides)
        r_.Fail("brush has more than " + std::to_string(kMaxBrushSides) + " sides", at + 4);
      w.brushes.push_back({static_cast<uint32_t>(first), static_cast<uint32_t>(count),
                           textureContents_[static_cast<size_t>(texture)]});
    }
    w.sides.reserve(sl.count);
    for (size_t i = 0; i < sl.count; ++i) {
      const size_t at = sl.offset + 8 * i;
      const int32_t plane = r_.I32(at);
      if (plane < 0 || static_cast<size_t>(plane) >= w.planes.size())
        r_.Fail("brush side plane index out of range", at);
      w.sides.push_back({static_cast<uint32_t>(plane)});
    }
    // Each leaf's list keeps the world's brushes (renumbered from 0) and drops the others.
    for (size_t i = 0; i < lb.count; ++i) {
      const int64_t b = r_.I32(lb.offset + 4 * i);
      if (b < 0 || b >= static_cast<int64_t>(bl.count))
        r_.Fail("leaf brush index out of range", lb.offset + 4 * i);
    }
    w.leaves.reserve(leafRanges.size());
    for (const auto& [first, count] : leafRanges) {
      BrushLeaf leaf;
      leaf.firstLeafBrush = static_cast<uint32_t>(w.leafBrushes.size());
      for (size_t k = first; k < first + count; ++k) {
        const int64_t b = r_.I32(lb.offset + 4 * k);
        if (b >= worldFirst && b < worldFirst + worldCount)
          w.leafBrushes.push_back(static_cast<uint32_t>(b - worldFirst));
      }
      // Overlapping leaf ranges could multiply the list: bounded like the faces' geometry.
      Spend(w.leafBrushes.size() - leaf.firstLeafBrush + 1, ll.offset);
      leaf.leafBrushCount = static_cast<uint32_t>(w.leafBrushes.size() - leaf.firstLeafBrush);
      w.leaves.push_back(leaf);
    }
  }

  point3 ParseVector(const Entity& e, const char* key, point3 fallback, size_t at) const {
    const std::string* s = e.Find(key);
    if (!s) return fallback;
    std::istringstream in(*s);
    point3 p;
    if (!(in >> p.x >> p.y >> p.z) || !IsFinite(p))
      r_.Fail(std::string("entities: bad \"") + key + "\" value \"" + *s + "\"", at);
    return p;
  }
  float ParseFloat(const Entity& e, const char* key, float fallback, size_t at) const {
    const std::string* s = e.Find(key);
    if (!s) return fallback;
    std::istringstream in(*s);
    float v = 0.0f;
    if (!(in >> v) || !std::isfinite(v))
      r_.Fail(std::string("entities: bad \"") + key + "\" value \"" + *s + "\"", at);
    return v;
  }

  void AddEntityObject(const std::string& cls, const Entity& e, size_t at) {
    if (cls == "info_player_deathmatch" || cls == "info_player_start" ||
        cls == "team_CTF_redspawn" || cls == "team_CTF_bluespawn") {
      const point3 origin = ParseVector(e, "origin", point3::Zero, at);
      const float yaw = ParseFloat(e, "angle", 0.0f, at) * std::numbers::pi_v<float> / 180.0f;
      Camera c;
      c.name = cls + " " + std::to_string(scene_.cameras.size());
      c.eye = Convert(origin + point3(0.0f, 0.0f, 48.0f));  // eye height above the spawn
      c.target = c.eye + Convert({std::cos(yaw), std::sin(yaw), 0.0f});
      c.up = {0.0f, 1.0f, 0.0f};
      c.fovX = std::numbers::pi_v<float> / 2.0f;
      c.zNear = 1.0f;  // Quake units: levels span thousands of them
      c.zFar = 16384.0f;
      scene_.cameras.push_back(c);
    } else if (cls == "light") {
      Light li;
      li.type = LightType::Point;
      li.position = Convert(ParseVector(e, "origin", point3::Zero, at));
      li.range = ParseFloat(e, "light", 300.0f, at);
      point3 c = ParseVector(e, "_color", {1.0f, 1.0f, 1.0f}, at);
      if (std::max({c.x, c.y, c.z}) > 1.0f) c /= 255.0f;  // some maps give 0..255
      li.diffuse = li.specular = color4(c.x, c.y, c.z, 1.0f);
      scene_.lights.push_back(li);
    }
  }

  // Output elements (vertices + indices) allowed per input byte: overlapping face ranges
  // must not blow memory up beyond a multiple of the file size.
  void Spend(size_t elements, size_t at) {
    budget_ = budget_ >= elements ? budget_ - elements : 0;
    if (budget_ == 0) r_.Fail("faces produce more geometry than the file size allows", at);
  }

  static Vertex Mix3(const Vertex& a, const Vertex& b, const Vertex& c, float t) {
    const float w0 = (1 - t) * (1 - t), w1 = 2 * t * (1 - t), w2 = t * t;
    Vertex v;
    v.pos = a.pos * w0 + b.pos * w1 + c.pos * w2;
    v.normal = a.normal * w0 + b.normal * w1 + c.normal * w2;
    v.st = {a.st.u * w0 + b.st.u * w1 + c.st.u * w2, a.st.v * w0 + b.st.v * w1 + c.st.v * w2};
    v.lm = {a.lm.u * w0 + b.lm.u * w1 + c.lm.u * w2, a.lm.v * w0 + b.lm.v * w1 + c.lm.v * w2};
    v.color = {a.color.r * w0 + b.color.r * w1 + c.color.r * w2,
               a.color.g * w0 + b.color.g * w1 + c.color.g * w2,
               a.color.b * w0 + b.color.b * w1 + c.color.b * w2,
               a.color.a * w0 + b.color.a * w1 + c.color.a * w2};
    return v;
  }

  // `sf`: the face's surface, whose static tcMod scale the texture coordinates take.
  void Emit(Mesh& m, const Vertex& v, const Surface& sf) {
    m.positions.push_back(Convert(v.pos));
    m.normals.push_back(Convert(v.normal).Normalize());
    m.uv0.push_back({v.st.u * sf.scaleU, v.st.v * sf.scaleV});
    m.uv1.push_back(v.lm);
    m.colors.push_back(v.color);
  }

  int MaterialFor(const Face& f) {
    const auto key = std::make_pair(f.texture, f.lmIndex < 0 ? -1 : f.lmIndex);
    const auto [it, added] = materialOf_.try_emplace(key, static_cast<int>(materialOf_.size()));
    if (added) materialKeys_.push_back(key);
    return it->second;
  }

  void BuildGeometry() {
    const int level = options_.patchLevel;
    Mesh mesh;
    mesh.name = "bsp";
    std::vector<std::vector<uint32_t>> byMaterial;
    auto bucket = [&](const Face& f) -> std::vector<uint32_t>& {
      const size_t m = static_cast<size_t>(MaterialFor(f));
      if (m >= byMaterial.size()) byMaterial.resize(m + 1);
      return byMaterial[m];
    };
    const size_t faceLump = lumps_[kFaces].offset;
    // Polygons and meshes first, so patch vertices follow them (see the header).
    for (size_t fi = 0; fi < faces_.size(); ++fi) {
      const Face& f = faces_[fi];
      if (f.type == 1)
        ++stats_.polygonFaces;
      else if (f.type == 3)
        ++stats_.meshFaces;
      else if (f.type == 2)
        ++stats_.patchFaces;
      else if (f.type == 4)
        ++stats_.billboardFaces;
      else
        ++stats_.otherFaces;
      if (f.type >= 1 && f.type <= 3) {
        const Surface& sf = SurfaceOf(f.texture);
        ++(sf.nodraw                       ? stats_.nodrawFaces
           : sf.sky                        ? stats_.skyFaces
           : sf.blend != BlendMode::Opaque ? stats_.blendedFaces
                                           : stats_.opaqueFaces);
      }
      if (f.type != 1 && f.type != 3) continue;
      Spend(static_cast<size_t>(f.numVertices) + static_cast<size_t>(f.numMeshVerts),
            faceLump + 104 * fi);
      const Surface& sf = SurfaceOf(f.texture);
      const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
      for (int k = 0; k < f.numVertices; ++k)
        Emit(mesh, vertices_[static_cast<size_t>(f.firstVertex + k)], sf);
      std::vector<uint32_t>& out = bucket(f);
      for (int k = 0; k < f.numMeshVerts; ++k)
        out.push_back(base +
                      static_cast<uint32_t>(meshVerts_[static_cast<size_t>(f.firstMeshVert + k)]));
    }
    const size_t side = static_cast<size_t>(level) + 1;
    for (size_t fi = 0; fi < faces_.size(); ++fi) {
      const Face& f = faces_[fi];
      if (f.type != 2) continue;
      const int piecesU = (f.patchW - 1) / 2, piecesV = (f.patchH - 1) / 2;
      const Surface& sf = SurfaceOf(f.texture);
      std::vector<uint32_t>& out = bucket(f);
      for (int pv = 0; pv < piecesV; ++pv) {
        for (int pu = 0; pu < piecesU; ++pu) {
          Spend(side * side + 6 * static_cast<size_t>(level) * static_cast<size_t>(level),
                faceLump + 104 * fi);
          auto control = [&](int i, int j) -> const Vertex& {
            return vertices_[static_cast<size_t>(f.firstVertex + (2 * pv + j) * f.patchW + 2 * pu +
                                                 i)];
          };
          const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
          for (size_t j = 0; j < side; ++j) {
            const float tv = static_cast<float>(j) / static_cast<float>(level);
            // Along v for each of the three control columns, then along u.
            std::array<Vertex, 3> column;
            for (int i = 0; i < 3; ++i)
              column[static_cast<size_t>(i)] =
                  Mix3(control(i, 0), control(i, 1), control(i, 2), tv);
            for (size_t i = 0; i < side; ++i) {
              const float tu = static_cast<float>(i) / static_cast<float>(level);
              Emit(mesh, Mix3(column[0], column[1], column[2], tu), sf);
            }
          }
          const bool solid =
              (textureContents_[static_cast<size_t>(f.texture)] & kContentsMoveSolid) != 0;
          for (size_t j = 0; j < static_cast<size_t>(level); ++j) {
            for (size_t i = 0; i < static_cast<size_t>(level); ++i) {
              const uint32_t a = base + static_cast<uint32_t>(j * side + i);
              const uint32_t b = a + 1, c = a + static_cast<uint32_t>(side), d = c + 1;
              // Same handedness as the stored polygons (checked by the winding test).
              out.insert(out.end(), {a, c, b, b, c, d});
              if (solid)
                scene_.collision.patchIndices.insert(scene_.collision.patchIndices.end(),
                                                     {a, c, b, b, c, d});
            }
          }
          stats_.patchTriangles += 2 * static_cast<size_t>(level) * static_cast<size_t>(level);
        }
      }
    }
    for (size_t m = 0; m < byMaterial.size(); ++m) {
      if (byMaterial[m].empty()) continue;
      MeshRange range;
      range.firstIndex = static_cast<uint32_t>(mesh.indices.size());
      range.indexCount = static_cast<uint32_t>(byMaterial[m].size());
      range.material = static_cast<int>(m);
      mesh.indices.insert(mesh.indices.end(), byMaterial[m].begin(), byMaterial[m].end());
      mesh.ranges.push_back(range);
    }
    scene_.collision.patchMesh = static_cast<int>(scene_.meshes.size());
    scene_.meshes.push_back(std::move(mesh));
    Instance inst;
    inst.mesh = 0;
    inst.world = matrix4::Identity;
    scene_.instances.push_back(inst);
  }

  // An RGBA8 texture, or nullopt if it does not decode, is too large, or would take the level's
  // decoded textures past kMaxTextureBytes (counted as missing).
  std::optional<Texture> Decode(const std::string& name, const std::vector<uint8_t>& bytes) {
    Image image;
    try {
      image = DecodeImage(name, bytes.data(), bytes.size(), kMaxImageSide);
    } catch (const LoadError&) {
      return std::nullopt;
    }
    const size_t withMips = image.pixels.size() * sizeof(uint32_t) / 3 * 4;
    if (textureBytes_ + withMips > kMaxTextureBytes) return std::nullopt;
    textureBytes_ += withMips;
    Texture t;
    t.name = name;
    // Image and Texture share the texel layout (bytes R, G, B, A).
    t.levels.push_back({image.width, image.height, std::move(image.pixels)});
    t.BuildMips();
    return t;
  }

  std::optional<Texture> FindTexture(const std::string& name) {
    for (const char* ext : {".tga", ".jpg"}) {
      const std::string file = name + ext;
      for (const auto& archive : archives) {
        // A damaged entry in a texture archive makes that texture missing, not the level.
        std::optional<std::vector<uint8_t>> bytes;
        try {
          bytes = archive->Read(file);
        } catch (const LoadError&) {
          continue;
        }
        if (bytes) {
          if (auto t = Decode(name, *bytes)) return t;
        }
      }
      if (looseRoot) {
        std::error_code ec;
        const auto path = *looseRoot / file;
        const auto size = std::filesystem::file_size(path, ec);
        if (!ec && size <= detail::kMaxArchiveEntryBytes) {
          std::ifstream in(path, std::ios::binary);
          std::vector<uint8_t> bytes(static_cast<size_t>(size));
          if (in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size)))
            if (auto t = Decode(name, bytes)) return t;
        }
      }
    }
    return std::nullopt;
  }

  size_t textureBytes_ = 0;

  int Checker() {
    if (checker_ < 0) {
      Texture t;
      t.name = "checker";
      t.levels.push_back({8, 8, {}});
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
          t.levels[0].texels.push_back((x + y) % 2 ? 0xFFFF00FFu : 0xFF000000u);  // magenta/black
      t.BuildMips();
      checker_ = static_cast<int>(scene_.textures.size());
      scene_.textures.push_back(std::move(t));
    }
    return checker_;
  }

  // ---- shaders ----

  // Every scripts/*.shader of the archives, in the order the header states; the first
  // definition of a name wins.
  void LoadShaders() {
    if (!options_.loadTextures || !options_.loadShaders) return;
    auto parse = [&](const std::string& file, const std::vector<uint8_t>& bytes) {
      ++stats_.shaderScripts;
      Q3ScriptResult r = ParseQ3Shaders(
          std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), file);
      for (Q3Shader& sh : r.shaders) {
        std::string name = sh.name;
        shaders_.try_emplace(std::move(name), std::move(sh));
      }
      for (std::string& w : r.warnings) stats_.shaderWarnings.push_back(std::move(w));
    };
    auto lower = [](std::string t) {
      std::transform(t.begin(), t.end(), t.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      return t;
    };
    // Script names under scripts/, those of `listed` first in its order, then the rest sorted.
    auto ordered = [&](std::vector<std::string> found, const std::optional<std::string>& listed) {
      std::sort(found.begin(), found.end());
      std::vector<std::string> out;
      if (listed) {
        Q3Tokenizer list(*listed);
        while (auto t = list.Next()) {
          const std::string want = "scripts/" + lower(std::string(t->text)) + ".shader";
          const auto it = std::find_if(found.begin(), found.end(),
                                       [&](const std::string& f) { return lower(f) == want; });
          if (it != found.end()) {
            out.push_back(*it);
            found.erase(it);
          }
        }
      }
      out.insert(out.end(), found.begin(), found.end());
      return out;
    };
    auto isScript = [&](const std::string& entry) {
      const std::string l = lower(entry);
      return l.size() > 15 && l.rfind("scripts/", 0) == 0 && l.find('/', 8) == std::string::npos &&
             l.compare(l.size() - 7, 7, ".shader") == 0;
    };
    for (const auto& archive : archives) {
      std::vector<std::string> found;
      for (const std::string& e : archive->Entries())
        if (isScript(e)) found.push_back(e);
      if (found.empty()) continue;
      std::optional<std::string> listed;
      try {
        if (auto b = archive->Read("scripts/shaderlist.txt"))
          listed = std::string(b->begin(), b->end());
      } catch (const LoadError&) {
      }
      for (const std::string& e : ordered(std::move(found), listed)) {
        try {
          if (auto bytes = archive->Read(e)) parse(archive->Path() + ":" + e, *bytes);
        } catch (const LoadError& error) {
          // A damaged script is a warning, never a failure of the level.
          stats_.shaderWarnings.push_back(error.what());
        }
      }
    }
    if (looseRoot) {
      std::error_code ec;
      std::vector<std::string> found;
      for (const auto& e : std::filesystem::directory_iterator(*looseRoot / "scripts", ec)) {
        const std::string rel = "scripts/" + e.path().filename().string();
        if (isScript(rel)) found.push_back(rel);
      }
      std::optional<std::string> listed;
      if (auto b = ReadLoose("scripts/shaderlist.txt")) listed = std::string(b->begin(), b->end());
      for (const std::string& rel : ordered(std::move(found), listed))
        if (auto bytes = ReadLoose(rel)) parse((*looseRoot / rel).string(), *bytes);
    }
    stats_.shadersParsed = shaders_.size();
  }

  std::optional<std::vector<uint8_t>> ReadLoose(const std::string& rel) const {
    std::error_code ec;
    const auto path = *looseRoot / rel;
    const auto size = std::filesystem::file_size(path, ec);
    if (ec || size > detail::kMaxArchiveEntryBytes) return std::nullopt;
    std::ifstream in(path, std::ios::binary);
    std::vector<uint8_t> bytes(static_cast<size_t>(size));
    if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size)))
      return std::nullopt;
    return bytes;
  }

  static constexpr uint32_t kSurfSky = 0x4, kSurfNoDraw = 0x80;

  static std::string StripExtension(const std::string& path) {
    const size_t dot = path.rfind('.'), slash = path.rfind('/');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path;
    return path.substr(0, dot);
  }

  static BlendMode BlendOf(const Q3Stage& st) {
    using F = Q3BlendFactor;
    if (!st.blended || (st.src == F::One && st.dst == F::Zero)) return BlendMode::Opaque;
    if (st.dst == F::One) return BlendMode::Add;  // ONE ONE, SRC_ALPHA ONE, DST_COLOR ONE ...
    if ((st.src == F::DstColor && st.dst == F::Zero) ||
        (st.src == F::Zero && st.dst == F::SrcColor))
      return BlendMode::Multiply;
    if (st.src == F::Zero && st.dst == F::OneMinusSrcColor) return BlendMode::Multiply;
    return BlendMode::Alpha;  // SRC_ALPHA ONE_MINUS_SRC_ALPHA, ONE ONE_MINUS_SRC_ALPHA, ...
  }

  const Surface& SurfaceOf(int texture) {
    const auto it = surfaces_.find(texture);
    if (it != surfaces_.end()) return it->second;
    Surface sf;
    std::string name = textureNames_[static_cast<size_t>(texture)];
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    const uint32_t flags = textureFlags_[static_cast<size_t>(texture)];
    const auto sh = shaders_.find(name);
    if (sh == shaders_.end()) {
      static const char* kInvisible[] = {"caulk",    "clip",       "trigger",        "hint",
                                         "skip",     "nodraw",     "nodrawnonsolid", "botclip",
                                         "weapclip", "areaportal", "clusterportal",  "donotenter",
                                         "fullclip", "origin"};
      const bool invisible =
          std::any_of(std::begin(kInvisible), std::end(kInvisible),
                      [&](const char* k) { return name == std::string("textures/common/") + k; });
      sf.nodraw = invisible || (flags & kSurfNoDraw) != 0;
      sf.sky = !sf.nodraw && (flags & kSurfSky) != 0;
      sf.image = name;
      if (sf.sky) sf.lightmapped = false;
      return surfaces_.emplace(texture, std::move(sf)).first->second;
    }
    const Q3Shader& q = sh->second;
    sf.byShader = sf.found = true;
    sf.twoSided = q.twoSided;
    sf.sky = q.sky;
    sf.nodraw = q.nodraw || q.fog || (q.stages.empty() && !q.sky);
    const Q3Stage* tex = nullptr;
    bool lightmapStage = false;
    for (const Q3Stage& st : q.stages) {
      if (st.IsLightmap()) {
        lightmapStage = true;
      } else if (tex == nullptr && !st.map.empty()) {
        tex = &st;
      }
    }
    sf.lightmapped = lightmapStage && !q.sky;
    if (tex != nullptr) {
      sf.white = Q3Equal(tex->map, "$whiteimage");
      sf.image = sf.white ? std::string() : StripExtension(tex->map);
      sf.clamp = tex->clamp;
      sf.alpha = tex->alphaConst;
      sf.cutOut = tex->alphaFunc != Q3AlphaFunc::None;
      sf.scaleU = tex->scaleU;
      sf.scaleV = tex->scaleV;
      if (tex->rgbConst)
        sf.tint = *tex->rgbConst;
      else if (!sf.lightmapped)
        sf.tint = color3(1, 1, 1) * options_.identityLight;
    }
    if (q.sky) {
      sf.farBox = q.skyFarBox;
      sf.blend = BlendMode::Opaque;
      if (tex == nullptr || (sf.white && !tex->rgbConst)) {
        sf.white = false;
        sf.image = q.skyFarBox.empty() ? std::string() : q.skyFarBox + "_up";
        sf.tint = color3(1, 1, 1) * options_.identityLight;
      }
    } else if (!q.stages.empty()) {
      sf.blend = BlendOf(q.stages.front());
    }
    return surfaces_.emplace(texture, std::move(sf)).first->second;
  }

  // ---- materials ----

  // A texture made once per (image, clamp, alpha) and kept: its Scene index, or -1 when the
  // image does not decode.
  int ImageTexture(const Surface& sf) {
    std::string key = sf.white ? "$whiteimage" : sf.image;
    if (sf.clamp) key += "|clamp";
    if (sf.alpha) key += "|alpha" + std::to_string(int(*sf.alpha * 255.0f + 0.5f));
    const auto it = images_.find(key);
    if (it != images_.end()) return it->second;
    std::optional<Texture> t;
    if (sf.white) {
      t = Solid(0xFFFFFFFFu, "$whiteimage");
    } else if (!sf.image.empty() && options_.loadTextures) {
      t = FindTexture(sf.image);
    }
    int index = -1;
    if (t) {
      if (sf.clamp) t->wrapU = t->wrapV = WrapMode::Clamp;
      if (sf.alpha) {
        const uint32_t a = uint32_t(std::clamp(*sf.alpha, 0.0f, 1.0f) * 255.0f + 0.5f) << 24;
        for (uint32_t& texel : t->levels[0].texels) texel = (texel & 0x00FFFFFFu) | a;
        t->BuildMips();
      }
      index = static_cast<int>(scene_.textures.size());
      scene_.textures.push_back(std::move(*t));
    }
    images_.emplace(std::move(key), index);
    return index;
  }

  static Texture Solid(uint32_t texel, std::string name) {
    Texture t;
    t.name = std::move(name);
    t.wrapU = t.wrapV = WrapMode::Clamp;
    t.levels.push_back({1, 1, {texel}});
    return t;
  }

  // A 1x1 "lightmap" of one colour, for unlit surfaces: texture * tint.
  int TintTexture(const color3& c) {
    uint32_t texel = 0xFF000000u;
    const float ch[3] = {c.r, c.g, c.b};
    for (int k = 0; k < 3; ++k)
      texel |= uint32_t(std::clamp(ch[k], 0.0f, 1.0f) * 255.0f + 0.5f) << (8 * k);
    const auto it = tints_.find(texel);
    if (it != tints_.end()) return it->second;
    const int index = static_cast<int>(scene_.textures.size());
    scene_.textures.push_back(Solid(texel, "tint"));
    tints_.emplace(texel, index);
    return index;
  }

  // The sky around the eye as a cube map (shade/cube_map.hpp), made once per sky texture:
  // from the farbox's six images where any exists, else from `dome` (the shader's first image,
  // its tint and tcMod scale; -1 for a tint alone) laid on a dome over the eye. The game draws
  // the farbox at identityLight; its sides, as it loads them (tr_sky's table), look along
  // Quake's +x (rt), -x (bk), +y (lf), -y (ft), +z (up), -z (dn), and side i's point (s, t) in
  // [-1, 1]^2 is the vector whose components are kSideAxes[i] (1: s, 2: t, 3: 1, negative:
  // negated), at texel u = (s + 1) / 2, v = (1 - t) / 2. The dome is gimbal's approximation of
  // the game's cloud layer: direction q (Quake's frame, unit length) shows the image at
  // (s, t) = (q.x, q.y) / (2 (|q.z| + 0.2)), times the scales.
  std::array<int, 6> SkyCube(int bspTexture, const Surface& sf, int dome) {
    const auto cached = skyCubes_.find(bspTexture);
    if (cached != skyCubes_.end()) return cached->second;
    static constexpr const char* kSuffix[6] = {"rt", "bk", "lf", "ft", "up", "dn"};
    static constexpr int kSideAxes[6][3] = {{3, -1, 2},  {-3, 1, 2},  {1, 3, 2},
                                            {-1, -3, 2}, {-2, -1, 3}, {2, -1, -3}};
    std::array<std::optional<Texture>, 6> box;
    bool anySide = false;
    if (!sf.farBox.empty() && options_.loadTextures) {
      for (size_t i = 0; i < 6; ++i) {
        box[i] = FindTexture(sf.farBox + "_" + kSuffix[i]);
        if (box[i]) box[i]->wrapU = box[i]->wrapV = WrapMode::Clamp;
        anySide = anySide || box[i].has_value();
      }
    }
    const Texture* domeTexture = dome >= 0 && scene_.textures[size_t(dome)].Width() > 1
                                     ? &scene_.textures[size_t(dome)]
                                     : nullptr;
    // A one-texel "image" ($whiteimage, or the dark blue of a sky with nothing to show).
    const uint32_t flat = dome >= 0 && domeTexture == nullptr
                              ? scene_.textures[size_t(dome)].levels[0].texels[0]
                              : 0xFFFFFFFFu;
    constexpr int kSide = 256;
    std::array<int, 6> faces{};
    std::array<Texture, 6> built;
    const float light = anySide ? options_.identityLight : 1.0f;
    const color3 tint = anySide ? color3(light, light, light) : sf.tint;
    for (int face = 0; face < 6; ++face) {
      Texture t;
      t.name = "sky " + std::to_string(face);
      t.wrapU = t.wrapV = WrapMode::Clamp;
      t.levels.push_back({kSide, kSide, std::vector<uint32_t>(size_t(kSide) * kSide)});
      for (int y = 0; y < kSide; ++y) {
        for (int x = 0; x < kSide; ++x) {
          const point3 g =
              CubeDirection(face, (float(x) + 0.5f) / kSide, (float(y) + 0.5f) / kSide);
          const point3 q = point3(g.x, g.z, g.y).Normalize();  // Quake's frame
          uint32_t texel = flat;
          if (anySide) {
            const float c[3] = {q.x, q.y, q.z};
            size_t major = 0;
            for (size_t k = 1; k < 3; ++k)
              if (std::fabs(c[k]) > std::fabs(c[major])) major = k;
            texel = 0xFF000000u;
            for (size_t i = 0; i < 6; ++i) {
              float b[3];
              bool faces3 = false;
              for (size_t k = 0; k < 3; ++k) {
                const int code = kSideAxes[i][k];
                const float v = code < 0 ? -c[k] : c[k];
                b[std::abs(code) - 1] = v;
                if (std::abs(code) == 3) faces3 = k == major && v > 0.0f;
              }
              if (!faces3) continue;
              if (box[i]) {
                const float su = 0.5f * (b[0] / b[2] + 1.0f), tv = 0.5f * (1.0f - b[1] / b[2]);
                texel = SampleTexel(*box[i], su, tv, 0.0f, 0.0f, 0.0f, 0.0f);
              }
              break;
            }
          } else if (domeTexture != nullptr) {
            const float h = 2.0f * (std::fabs(q.z) + 0.2f);
            texel = SampleTexel(*domeTexture, q.x / h * sf.scaleU, q.y / h * sf.scaleV, 0.0f, 0.0f,
                                0.0f, 0.0f);
          }
          const float ch[3] = {tint.r, tint.g, tint.b};
          uint32_t out = 0xFF000000u;
          for (int k = 0; k < 3; ++k) {
            const float v = float((texel >> (8 * k)) & 0xFFu) * ch[k];
            out |= uint32_t(std::clamp(v + 0.5f, 0.0f, 255.0f)) << (8 * k);
          }
          t.levels[0].texels[size_t(y) * kSide + size_t(x)] = out;
        }
      }
      built[size_t(face)] = std::move(t);
    }
    // Only now into the scene: box[] and domeTexture point into its textures, which a push_back
    // may move.
    for (int face = 0; face < 6; ++face) {
      faces[size_t(face)] = static_cast<int>(scene_.textures.size());
      scene_.textures.push_back(std::move(built[size_t(face)]));
    }
    skyCubes_.emplace(bspTexture, faces);
    return faces;
  }

  void BuildMaterials() {
    // Lightmaps first: lightmap i is texture i.
    const LumpRange& lm = lumps_[kLightmaps];
    for (size_t i = 0; i < lm.count; ++i) {
      const uint8_t* src = r_.b_.data() + lm.offset + kLightmapBytes * i;
      Texture t;
      t.name = "lightmap " + std::to_string(i);
      t.wrapU = t.wrapV = WrapMode::Clamp;
      t.levels.push_back({128, 128, {}});
      auto& texels = t.levels[0].texels;
      texels.resize(kLightmapSide * kLightmapSide);
      for (size_t p = 0; p < texels.size(); ++p) {
        float c[3];
        for (int k = 0; k < 3; ++k)
          c[k] = src[3 * p + static_cast<size_t>(k)] * options_.overbright;
        // Hue-preserving clamp: scale the whole colour down by its brightest channel.
        const float peak = std::max({c[0], c[1], c[2]});
        const float s = peak > 255.0f ? 255.0f / peak : 1.0f;
        uint32_t texel = 0xFF000000u;
        for (int k = 0; k < 3; ++k) {
          const float v = std::clamp(c[k] * s + 0.5f, 0.0f, 255.0f);
          texel |= static_cast<uint32_t>(v) << (8 * k);
        }
        texels[p] = texel;
      }
      t.BuildMips();
      scene_.textures.push_back(std::move(t));
    }
    // BSP texture index -> Scene texture index (the checker when unresolved).
    std::map<int, int> textureOf;
    for (const auto& [tex, lmIndex] : materialKeys_) {
      const Surface& sf = SurfaceOf(tex);
      auto it = textureOf.find(tex);
      if (it == textureOf.end()) {
        int index = -1;
        if (!sf.nodraw) index = ImageTexture(sf);
        const bool imageFound = index >= 0;
        if (sf.byShader) {
          ++stats_.texturesByShader;
          if (!imageFound && !sf.nodraw && !(sf.sky && sf.image.empty()))
            ++stats_.shaderImagesMissing;
        }
        if (sf.byShader || imageFound) {
          ++stats_.texturesResolved;
        } else {
          ++stats_.texturesMissing;
        }
        if (index < 0 && !sf.nodraw) {
          // A sky with nothing to show is a dark blue, never the checker or a white slab.
          index = sf.sky ? TintTexture(color3(0.16f, 0.2f, 0.3f)) : Checker();
        }
        it = textureOf.emplace(tex, index).first;
      }
      Material m;
      m.name = textureNames_[static_cast<size_t>(tex)];
      if (lmIndex >= 0) m.name += " lm" + std::to_string(lmIndex);
      m.diffuse = m.ambient = color4::White;  // the texture and lightmap carry the colour
      m.diffuseTexture = it->second;
      m.nodraw = sf.nodraw;
      m.sky = sf.sky;
      m.twoSided = sf.twoSided;
      m.blend = sf.blend;
      m.alphaTest = sf.cutOut;
      if (sf.sky) m.skyFaces = SkyCube(tex, sf, it->second);
      if (sf.nodraw) {
        m.diffuseTexture = -1;
      } else if (sf.lightmapped && lmIndex >= 0) {
        m.lightmap = lmIndex;
      } else if (sf.byShader || sf.sky) {
        m.lightmap = TintTexture(sf.tint);
      } else {
        m.lightmap = -1;  // the game's vertex-lit surfaces: lit by the scene's lights
      }
      scene_.materials.push_back(std::move(m));
    }
  }

  Reader r_;
  const Quake3Options& options_;
  Quake3Stats& stats_;
  std::array<LumpRange, 17> lumps_{};
  std::vector<std::string> textureNames_;
  std::vector<uint32_t> textureContents_;
  std::vector<uint32_t> textureFlags_;  // the compiler's surface flags (kSurf*)
  std::vector<Vertex> vertices_;
  std::vector<int32_t> meshVerts_;
  std::vector<Face> faces_;
  Scene scene_;
  size_t budget_ = 0;
  std::map<std::pair<int, int>, int> materialOf_;
  std::vector<std::pair<int, int>> materialKeys_;
  int checker_ = -1;
  std::unordered_map<std::string, Q3Shader> shaders_;
  std::map<int, Surface> surfaces_;  // by BSP texture index
  std::unordered_map<std::string, int> images_;
  std::map<uint32_t, int> tints_;
  std::map<int, std::array<int, 6>> skyCubes_;  // by BSP texture index
};

std::vector<uint8_t> ReadFile(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw LoadError(path, "cannot open file (" + ec.message() + ")");
  if (size > detail::kMaxArchiveEntryBytes)
    throw LoadError(path, "file of " + std::to_string(size) + " bytes is too large");
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  if (!in || !in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size)))
    throw LoadError(path, "cannot read file");
  return bytes;
}

Scene Load(const std::string& name, std::span<const uint8_t> bytes, const Quake3Options& options,
           Quake3Stats* stats, std::vector<std::unique_ptr<detail::Pk3>> archives,
           std::optional<std::filesystem::path> looseRoot) {
  if (options.patchLevel < 1 || options.patchLevel > 64)
    throw LoadError(name, "patchLevel " + std::to_string(options.patchLevel) + " is outside 1..64");
  if (!std::isfinite(options.overbright) || options.overbright < 0.0f)
    throw LoadError(name, "overbright must be finite and non-negative");
  Quake3Stats local;
  Loader loader(name, bytes, options, local);
  loader.archives = std::move(archives);
  loader.looseRoot = std::move(looseRoot);
  Scene scene = loader.Run();
  if (stats) *stats = std::move(local);
  return scene;
}

// The other .pk3 files in `dir`, sorted by name, except `self`.
std::vector<std::filesystem::path> SiblingArchives(const std::filesystem::path& dir,
                                                   const std::filesystem::path& self) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir.empty() ? "." : dir, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext != ".pk3") continue;
    std::error_code eq;
    if (!self.empty() && std::filesystem::equivalent(e.path(), self, eq)) continue;
    out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

Scene LoadQuake3FromMemory(const std::string& name, std::span<const uint8_t> bytes,
                           const Quake3Options& options, Quake3Stats* stats) {
  return Load(name, bytes, options, stats, {}, std::nullopt);
}

Scene LoadQuake3(const std::string& spec, const Quake3Options& options, Quake3Stats* stats) {
  // "archive.pk3:entry" when the part before the last ':' names a .pk3 (a drive letter or a
  // plain path has no such suffix).
  const size_t colon = spec.rfind(':');
  std::string archivePath, entry;
  if (colon != std::string::npos) {
    std::string head = spec.substr(0, colon);
    std::string lower = head;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (lower.size() >= 4 && lower.compare(lower.size() - 4, 4, ".pk3") == 0) {
      archivePath = std::move(head);
      entry = spec.substr(colon + 1);
    }
  }
  std::vector<std::unique_ptr<detail::Pk3>> archives;
  auto addSiblings = [&](const std::filesystem::path& dir, const std::filesystem::path& self) {
    if (!options.loadTextures) return;
    for (const auto& p : SiblingArchives(dir, self)) {
      try {
        archives.push_back(std::make_unique<detail::Pk3>(p.string()));
      } catch (const LoadError&) {
        // A broken neighbour only means fewer textures.
      }
    }
  };
  if (archivePath.empty()) {
    const std::vector<uint8_t> bytes = ReadFile(spec);
    const std::filesystem::path root = std::filesystem::path(spec).parent_path().parent_path();
    addSiblings(root, {});
    return Load(spec, bytes, options, stats, std::move(archives), root);
  }
  auto own = std::make_unique<detail::Pk3>(archivePath);
  std::optional<std::vector<uint8_t>> bytes = own->Read(entry);
  if (!bytes) throw LoadError(archivePath, "no entry \"" + entry + "\" in the archive");
  archives.push_back(std::move(own));
  addSiblings(std::filesystem::path(archivePath).parent_path(), archivePath);
  return Load(spec, *bytes, options, stats, std::move(archives), std::nullopt);
}

}  // namespace gimbal
