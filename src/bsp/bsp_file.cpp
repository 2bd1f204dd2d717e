// Writing and reading .gbsp files, with every index and count checked on the way in.
#include "gimbal/bsp/bsp_file.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "gimbal/core/error.hpp"

namespace gimbal {
namespace {

static_assert(std::endian::native == std::endian::little, ".gbsp is written in host order");

constexpr char kMagic[4] = {'G', 'B', 'S', 'P'};
constexpr size_t kNodeBytes = 64, kPolygonBytes = 12, kVertexBytes = 12, kRefBytes = 4,
                 kTriangleBytes = 36, kInstanceBytes = 4;

struct Writer {
  std::vector<uint8_t> bytes;
  template <class T>
  void Put(T v) {
    static_assert(std::is_trivially_copyable_v<T> && (sizeof(T) == 4 || sizeof(T) == 8));
    const size_t at = bytes.size();
    bytes.resize(at + sizeof(T));
    std::memcpy(bytes.data() + at, &v, sizeof(T));
  }
  void Put(const point3& p) {
    Put(p.x);
    Put(p.y);
    Put(p.z);
  }
};

struct Reader {
  const std::string& name;
  std::span<const uint8_t> bytes;
  size_t at = 0;

  [[noreturn]] void Fail(const std::string& what) const {
    throw LoadError::AtOffset(name, what, at);
  }
  template <class T>
  T Get() {
    if (bytes.size() - at < sizeof(T)) Fail("file ends early");
    T v;
    std::memcpy(&v, bytes.data() + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  float Finite(const char* what) {
    const float f = Get<float>();
    if (!std::isfinite(f)) Fail(std::string(what) + " is not a finite number");
    return f;
  }
  point3 FinitePoint(const char* what) {
    const float x = Finite(what), y = Finite(what), z = Finite(what);
    return {x, y, z};
  }
};

}  // namespace

std::vector<uint8_t> SaveBspToMemory(const BspTree& tree) {
  Writer w;
  for (char c : kMagic) w.bytes.push_back(uint8_t(c));
  w.Put(kBspFileVersion);
  w.Put(uint64_t(tree.Nodes().size()));
  w.Put(uint64_t(tree.Polygons().size()));
  w.Put(uint64_t(tree.Vertices().size()));
  w.Put(uint64_t(tree.TriangleRefs().size()));
  w.Put(uint64_t(tree.Triangles().size()));
  w.Put(uint64_t(tree.InstanceFirstTriangle().size()));
  w.Put(tree.Epsilon());
  const BspStats& s = tree.Stats();
  w.Put(uint64_t(s.polygonsIn));
  w.Put(uint64_t(s.degenerate));
  w.Put(uint64_t(s.splits));
  w.Put(uint32_t(s.closed));
  w.Put(s.buildMs);
  for (const BspTree::Node& n : tree.Nodes()) {
    w.Put(n.plane.n);
    w.Put(n.plane.d);
    w.Put(n.front);
    w.Put(n.back);
    w.Put(n.firstPolygon);
    w.Put(n.polygonCount);
    w.Put(n.firstTriangleRef);
    w.Put(n.triangleRefCount);
    w.Put(n.bounds.min);
    w.Put(n.bounds.max);
  }
  for (const BspTree::Polygon& p : tree.Polygons()) {
    w.Put(p.firstVertex);
    w.Put(p.vertexCount);
    w.Put(p.triangle);
  }
  for (const point3& v : tree.Vertices()) w.Put(v);
  for (uint32_t r : tree.TriangleRefs()) w.Put(r);
  for (const triangle3& t : tree.Triangles()) {
    w.Put(t.a);
    w.Put(t.b);
    w.Put(t.c);
  }
  for (uint32_t f : tree.InstanceFirstTriangle()) w.Put(f);
  return std::move(w.bytes);
}

void SaveBsp(const BspTree& tree, const std::string& path) {
  const std::vector<uint8_t> bytes = SaveBspToMemory(tree);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  out.close();
  if (!out) throw std::runtime_error(path + ": cannot write");
}

BspTree LoadBspFromMemory(const std::string& name, std::span<const uint8_t> bytes) {
  Reader r{name, bytes};
  if (bytes.size() < 4 || std::memcmp(bytes.data(), kMagic, 4) != 0)
    throw LoadError(name, "not a .gbsp file (no GBSP magic)");
  r.at = 4;
  const uint32_t version = r.Get<uint32_t>();
  if (version != kBspFileVersion)
    r.Fail("unsupported .gbsp version " + std::to_string(version) + " (this build reads " +
           std::to_string(kBspFileVersion) + ")");
  const uint64_t nodes = r.Get<uint64_t>(), polygons = r.Get<uint64_t>(),
                 vertices = r.Get<uint64_t>(), refs = r.Get<uint64_t>(),
                 triangles = r.Get<uint64_t>(), instances = r.Get<uint64_t>();
  BspTree::Parts parts;
  parts.epsilon = r.Get<float>();
  if (!std::isfinite(parts.epsilon) || parts.epsilon < 0.0f) r.Fail("bad epsilon");
  parts.stats.polygonsIn = size_t(r.Get<uint64_t>());
  parts.stats.degenerate = size_t(r.Get<uint64_t>());
  parts.stats.splits = size_t(r.Get<uint64_t>());
  const uint32_t closed = r.Get<uint32_t>();
  if (closed > 1) r.Fail("bad closed flag");
  parts.stats.closed = closed == 1;
  parts.stats.buildMs = r.Get<double>();
  // The arrays must fill the rest of the file exactly; checked before allocating anything. Each
  // index is 32 bits, so no count may pass 2^32 (which also keeps the products below in range).
  constexpr uint64_t kMaxCount = 0xFFFFFFFFull;
  for (uint64_t c : {nodes, polygons, vertices, refs, triangles, instances})
    if (c > kMaxCount) r.Fail("a count of " + std::to_string(c) + " is too large");
  const uint64_t need = nodes * kNodeBytes + polygons * kPolygonBytes + vertices * kVertexBytes +
                        refs * kRefBytes + triangles * kTriangleBytes + instances * kInstanceBytes;
  if (need != bytes.size() - r.at)
    r.Fail("the counts need " + std::to_string(need) + " bytes of arrays, the file has " +
           std::to_string(bytes.size() - r.at));
  if (parts.stats.polygonsIn + parts.stats.degenerate != triangles)
    r.Fail("the polygon counts do not add up to the triangles");

  parts.nodes.resize(size_t(nodes));
  for (size_t i = 0; i < parts.nodes.size(); ++i) {
    BspTree::Node& n = parts.nodes[i];
    const point3 normal = r.FinitePoint("a node's plane");
    const float d = r.Finite("a node's plane");
    if (std::abs(normal.MagSquared() - 1.0f) > 1e-3f)
      r.Fail("node " + std::to_string(i) + ": the plane's normal is not unit length");
    n.plane = plane3(normal, d);
    n.front = r.Get<int32_t>();
    n.back = r.Get<int32_t>();
    n.firstPolygon = r.Get<uint32_t>();
    n.polygonCount = r.Get<uint32_t>();
    n.firstTriangleRef = r.Get<uint32_t>();
    n.triangleRefCount = r.Get<uint32_t>();
    const point3 lo = r.FinitePoint("a node's bounds"), hi = r.FinitePoint("a node's bounds");
    n.bounds = aabb3(lo, hi);
    const std::string at = "node " + std::to_string(i) + ": ";
    for (int32_t child : {n.front, n.back})
      if (!(child == BspTree::kEmpty || child == BspTree::kSolid ||
            (child > int32_t(i) && uint64_t(child) < nodes)))
        r.Fail(at + "child " + std::to_string(child) + " is not a later node or a leaf");
    if (uint64_t(n.firstPolygon) + n.polygonCount > polygons) r.Fail(at + "pieces out of range");
    if (uint64_t(n.firstTriangleRef) + n.triangleRefCount > refs)
      r.Fail(at + "triangle refs out of range");
    if (n.polygonCount == 0 && (n.front < 0 || n.back < 0))
      r.Fail(at + "a leaf under a node without pieces");
  }
  parts.polygons.resize(size_t(polygons));
  for (BspTree::Polygon& p : parts.polygons) {
    p.firstVertex = r.Get<uint32_t>();
    p.vertexCount = r.Get<uint32_t>();
    p.triangle = r.Get<uint32_t>();
    if (p.vertexCount < 3 || uint64_t(p.firstVertex) + p.vertexCount > vertices)
      r.Fail("a piece's vertices are out of range");
    if (p.triangle >= triangles) r.Fail("a piece's triangle is out of range");
  }
  parts.vertices.resize(size_t(vertices));
  for (point3& v : parts.vertices) v = r.FinitePoint("a vertex");
  parts.triangleRefs.resize(size_t(refs));
  for (uint32_t& t : parts.triangleRefs) {
    t = r.Get<uint32_t>();
    if (t >= triangles) r.Fail("a triangle ref is out of range");
  }
  parts.triangles.resize(size_t(triangles));
  for (triangle3& t : parts.triangles) {  // degenerate ones may hold anything: no query reads them
    for (point3* p : {&t.a, &t.b, &t.c}) {
      const float x = r.Get<float>(), y = r.Get<float>(), z = r.Get<float>();
      *p = point3(x, y, z);
    }
  }
  for (uint32_t t : parts.triangleRefs) {
    const triangle3& tri = parts.triangles[t];
    for (const point3& p : {tri.a, tri.b, tri.c})
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw LoadError(name, "triangle " + std::to_string(t) + " is referenced but not finite");
  }
  parts.instanceFirstTriangle.resize(size_t(instances));
  for (size_t i = 0; i < parts.instanceFirstTriangle.size(); ++i) {
    const uint32_t f = r.Get<uint32_t>();
    if (f > triangles || (i == 0 && f != 0) || (i > 0 && f < parts.instanceFirstTriangle[i - 1]))
      r.Fail("instance first triangles are not increasing from 0 within the triangles");
    parts.instanceFirstTriangle[i] = f;
  }
  // One tree: every node but the root is the child of exactly one node (children come after
  // their parents, so there is no cycle); depth and leaves from the structure.
  std::vector<uint32_t> depth(parts.nodes.size(), 0);
  if (!parts.nodes.empty()) depth[0] = 1;
  for (size_t i = 0; i < parts.nodes.size(); ++i) {
    const BspTree::Node& n = parts.nodes[i];
    if (depth[i] == 0) throw LoadError(name, "node " + std::to_string(i) + " is no node's child");
    for (int32_t child : {n.front, n.back}) {
      if (child < 0) continue;
      if (depth[size_t(child)] != 0)
        throw LoadError(name, "node " + std::to_string(child) + " is the child of two nodes");
      depth[size_t(child)] = depth[i] + 1;
    }
    parts.stats.maxDepth = std::max<size_t>(parts.stats.maxDepth, depth[i]);
    parts.stats.emptyLeaves += n.front == BspTree::kEmpty;
    parts.stats.solidLeaves += n.back == BspTree::kSolid;
  }
  parts.stats.nodes = parts.nodes.size();
  parts.stats.polygonsOut = parts.polygons.size();
  return BspTree(std::move(parts));
}

BspTree LoadBsp(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw LoadError(path, "no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LoadError(path, "cannot open");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw LoadError(path, "cannot read");
  in.seekg(0);
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!in) throw LoadError(path, "cannot read");
  return LoadBspFromMemory(path, bytes);
}

}  // namespace gimbal
