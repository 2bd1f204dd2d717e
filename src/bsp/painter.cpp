// The painter's piece mesh (painter.hpp): attributes by barycentric weights, T-junctions found
// through a uniform grid of the pieces' vertices, fans that keep every edge's vertices.
#include "gimbal/bsp/painter.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <climits>
#include <cmath>
#include <iterator>
#include <span>
#include <unordered_map>
#include <utility>

#include "gimbal/core/check.hpp"
#include "gimbal/math/matrix4.hpp"

namespace gimbal {
namespace {

constexpr int kNotDrawn = INT_MIN;  // a triangle outside every range of its mesh

struct D3 {
  double x = 0, y = 0, z = 0;
};
D3 ToD(const point3& p) { return {p.x, p.y, p.z}; }
D3 Sub(const D3& a, const D3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double Dot(const D3& a, const D3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

// The barycentric weights of p (projected onto the triangle's plane) in (a, b, c).
std::array<double, 3> Barycentric(const triangle3& tri, const point3& p) {
  const D3 a = ToD(tri.a), e1 = Sub(ToD(tri.b), a), e2 = Sub(ToD(tri.c), a), q = Sub(ToD(p), a);
  const double d11 = Dot(e1, e1), d12 = Dot(e1, e2), d22 = Dot(e2, e2);
  const double q1 = Dot(q, e1), q2 = Dot(q, e2);
  const double den = d11 * d22 - d12 * d12;
  if (!(den > 0.0)) return {1.0, 0.0, 0.0};  // no area: the tree keeps no pieces of those
  const double u = (d22 * q1 - d12 * q2) / den, v = (d11 * q2 - d12 * q1) / den;
  return {1.0 - u - v, u, v};
}

std::array<uint32_t, 3> Bits(const point3& p) {
  return {std::bit_cast<uint32_t>(p.x), std::bit_cast<uint32_t>(p.y), std::bit_cast<uint32_t>(p.z)};
}
bool BitsLess(const point3& a, const point3& b) { return Bits(a) < Bits(b); }

// The pieces' distinct vertex positions in a uniform grid of cells `h` wide.
class VertexGrid {
 public:
  // `vertices` but those in `corners` (both sorted by Bits).
  VertexGrid(std::span<const point3> vertices, const std::vector<point3>& corners, double h)
      : h_(h) {
    const aabb3 box = aabb3::FromPoints(vertices);
    lo_ = ToD(box.min);
    const D3 extent = Sub(ToD(box.max), lo_);
    // At most 2^20 cells a side, so that keys fit 21 bits per axis with a cell to spare.
    h_ = std::max({h_, extent.x / double(1 << 20), extent.y / double(1 << 20),
                   extent.z / double(1 << 20), 1e-30});
    // Distinct positions, bit for bit.
    std::vector<point3> sorted(vertices.begin(), vertices.end());
    auto key = [](const point3& p) {
      return std::array<uint32_t, 3>{std::bit_cast<uint32_t>(p.x), std::bit_cast<uint32_t>(p.y),
                                     std::bit_cast<uint32_t>(p.z)};
    };
    std::sort(sorted.begin(), sorted.end(),
              [&](const point3& a, const point3& b) { return key(a) < key(b); });
    sorted.erase(std::unique(sorted.begin(), sorted.end(),
                             [&](const point3& a, const point3& b) { return key(a) == key(b); }),
                 sorted.end());
    std::vector<point3> splits;
    std::set_difference(sorted.begin(), sorted.end(), corners.begin(), corners.end(),
                        std::back_inserter(splits),
                        [&](const point3& a, const point3& b) { return key(a) < key(b); });
    sorted.swap(splits);
    std::vector<std::pair<uint64_t, uint32_t>> cells;
    cells.reserve(sorted.size());
    for (const point3& p : sorted) {
      const auto c = CellOf(ToD(p));
      cells.emplace_back(Key(c[0], c[1], c[2]), uint32_t(points_.size()));
      points_.push_back(p);
    }
    std::sort(cells.begin(), cells.end());
    order_.reserve(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) {
      order_.push_back(cells[i].second);
      auto [it, fresh] = ranges_.try_emplace(cells[i].first, uint32_t(i), uint32_t(i + 1));
      if (!fresh) it->second.second = uint32_t(i + 1);
    }
  }

  // Appends to `out` the positions strictly inside segment a -> b: within eps of it, farther
  // than eps from both ends, with their parameter along it, in order. `cells` is scratch.
  void OnSegment(const point3& a, const point3& b, double eps,
                 std::vector<std::pair<double, point3>>& out, std::vector<uint64_t>& cells) const {
    const D3 da = ToD(a), d = Sub(ToD(b), da);
    const double len2 = Dot(d, d);
    if (!(len2 > 0.0)) return;
    // The cells of the segment's parts, each at most h long, in boxes grown by eps: those hold
    // every point within eps of the segment, and a part's box spans at most 3 cells a side.
    const auto parts = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(std::sqrt(len2) / h_)));
    cells.clear();
    for (int64_t s = 0; s < parts; ++s) {
      const double f0 = double(s) / double(parts), f1 = double(s + 1) / double(parts);
      const D3 p0 = {da.x + d.x * f0, da.y + d.y * f0, da.z + d.z * f0};
      const D3 p1 = {da.x + d.x * f1, da.y + d.y * f1, da.z + d.z * f1};
      const auto lo = CellOf(
          {std::min(p0.x, p1.x) - eps, std::min(p0.y, p1.y) - eps, std::min(p0.z, p1.z) - eps});
      const auto hi = CellOf(
          {std::max(p0.x, p1.x) + eps, std::max(p0.y, p1.y) + eps, std::max(p0.z, p1.z) + eps});
      for (int64_t z = lo[2]; z <= hi[2]; ++z)
        for (int64_t y = lo[1]; y <= hi[1]; ++y)
          for (int64_t x = lo[0]; x <= hi[0]; ++x) cells.push_back(Key(x, y, z));
    }
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    const double eps2 = eps * eps;
    const size_t first = out.size();
    for (const uint64_t k : cells) {
      const auto it = ranges_.find(k);
      if (it == ranges_.end()) continue;
      for (uint32_t i = it->second.first; i < it->second.second; ++i) {
        const point3& p = points_[order_[i]];
        const D3 q = Sub(ToD(p), da);
        const double t = Dot(q, d) / len2;
        if (!(t > 0.0 && t < 1.0)) continue;
        const D3 off = {q.x - d.x * t, q.y - d.y * t, q.z - d.z * t};
        if (Dot(off, off) > eps2) continue;
        const D3 toB = Sub(q, d);
        if (Dot(q, q) <= eps2 || Dot(toB, toB) <= eps2) continue;
        out.emplace_back(t, p);
      }
    }
    std::sort(out.begin() + ptrdiff_t(first), out.end(),
              [](const auto& x, const auto& y) { return x.first < y.first; });
  }

 private:
  std::array<int64_t, 3> CellOf(const D3& p) const {
    return {int64_t(std::floor((p.x - lo_.x) / h_)), int64_t(std::floor((p.y - lo_.y) / h_)),
            int64_t(std::floor((p.z - lo_.z) / h_))};
  }
  // Cells -1 .. 2^20 + 1 a side (samples stay inside the box; neighbours one beyond).
  static uint64_t Key(int64_t x, int64_t y, int64_t z) {
    constexpr int64_t kMask = (int64_t(1) << 21) - 1;
    return uint64_t((x + 1) & kMask) | uint64_t((y + 1) & kMask) << 21 |
           uint64_t((z + 1) & kMask) << 42;
  }

  double h_;
  D3 lo_;
  std::vector<point3> points_;
  std::vector<uint32_t> order_;  // points by cell
  std::unordered_map<uint64_t, std::pair<uint32_t, uint32_t>> ranges_;
};

// A piece vertex: its position and where it came from.
struct PieceVertex {
  point3 p;
  bool original;  // one of the tree polygon's own vertices
};

}  // namespace

PainterMesh PainterMesh::Build(const Scene& source, const BspTree& tree) {
  const auto start = std::chrono::steady_clock::now();
  PainterMesh out;
  out.scene.materials = source.materials;
  out.scene.textures = source.textures;
  out.scene.lights = source.lights;
  out.scene.cameras = source.cameras;
  out.scene.ambient = source.ambient;

  // Which attributes the piece mesh carries, and each used mesh's triangle materials.
  bool normals = false, uv0 = false, uv1 = false, colors = false, allColors = true;
  std::vector<normalMatrix> normalMatrices;
  std::vector<std::vector<int>> triangleMaterial(source.meshes.size());
  for (const Instance& inst : source.instances) {
    normalMatrices.push_back(normalMatrix::Of(inst.world));
    if (inst.mesh < 0 || size_t(inst.mesh) >= source.meshes.size()) continue;
    const Mesh& m = source.meshes[size_t(inst.mesh)];
    const size_t n = m.positions.size();
    normals |= m.normals.size() == n;
    uv0 |= m.uv0.size() == n;
    uv1 |= m.uv1.size() == n;
    colors = true;
    allColors &= m.colors.size() == n;
    std::vector<int>& table = triangleMaterial[size_t(inst.mesh)];
    if (!table.empty() || m.TriangleCount() == 0) continue;
    // As the renderer draws them: every triangle of a range, in the range's material; with no
    // ranges, all in the default material (-1).
    table.assign(m.TriangleCount(), m.ranges.empty() ? -1 : kNotDrawn);
    for (const MeshRange& r : m.ranges)
      for (size_t t = r.firstIndex / 3; t < (size_t(r.firstIndex) + r.indexCount) / 3; ++t)
        if (t < table.size()) table[t] = r.material;
  }
  colors &= allColors;

  const std::span<const BspTree::Polygon> polygons = tree.Polygons();
  const std::span<const point3> vertices = tree.Vertices();
  const std::span<const triangle3> triangles = tree.Triangles();
  // On an edge: within a quarter of the tree's epsilon. Split vertices lie on the edges they
  // split to a few rounding steps; at the whole epsilon a split vertex merely near an unrelated
  // edge (among the bunny's small triangles) bent that edge off its neighbour's: a crack.
  const double eps = 0.25 * double(tree.Epsilon());
  // The grid's cells: about an edge long (each edge then looks at a few cells), and at least
  // 2 eps wide.
  double edgeSum = 0.0;
  size_t edgeCount = 0;
  for (const BspTree::Polygon& poly : polygons)
    for (uint32_t k = 0; k < poly.vertexCount; ++k) {
      const D3 e = Sub(ToD(vertices[poly.firstVertex + (k + 1) % poly.vertexCount]),
                       ToD(vertices[poly.firstVertex + k]));
      edgeSum += std::sqrt(Dot(e, e));
      ++edgeCount;
    }
  const double h = std::max(edgeCount > 0 ? edgeSum / double(edgeCount) : 1.0, 2.0 * eps);
  // Only split vertices make T-junctions the source did not have: the source's own corners stay
  // out of the grid (a corner near another triangle's edge is not on it, and the source is
  // drawn with whatever T-junctions it has).
  std::vector<point3> corners;
  corners.reserve(triangles.size() * 3);
  for (const triangle3& t : triangles) corners.insert(corners.end(), {t.a, t.b, t.c});
  std::sort(corners.begin(), corners.end(), BitsLess);
  const VertexGrid grid(vertices, corners, h);

  Mesh mesh;
  mesh.name = "bsp pieces";
  out.firstIndex.reserve(polygons.size() + 1);
  out.material.reserve(polygons.size());
  std::vector<PieceVertex> ring;
  std::vector<std::pair<double, point3>> onEdge;
  std::vector<uint64_t> cells;
  std::vector<bool> edgeGained;
  for (const BspTree::Polygon& poly : polygons) {
    out.firstIndex.push_back(uint32_t(out.indices.size()));
    const BspTree::Source src = tree.SourceOf(poly.triangle);
    GIMBAL_CHECK(src.instance < source.instances.size());  // a tree of this scene
    const Instance& inst = source.instances[src.instance];
    GIMBAL_CHECK(src.triangle < triangleMaterial[size_t(inst.mesh)].size());
    const Mesh& m = source.meshes[size_t(inst.mesh)];
    const int material = triangleMaterial[size_t(inst.mesh)][src.triangle];
    out.material.push_back(material);
    if (material == kNotDrawn) continue;
    const uint32_t* idx = m.indices.data() + size_t(src.triangle) * 3;
    const size_t n = m.positions.size();
    if (idx[0] >= n || idx[1] >= n || idx[2] >= n) continue;  // the renderer skips those too

    // The ring: the polygon's vertices, each followed by what lies on its edge to the next.
    ring.clear();
    edgeGained.assign(poly.vertexCount, false);
    for (uint32_t k = 0; k < poly.vertexCount; ++k) {
      const point3& a = vertices[poly.firstVertex + k];
      const point3& b = vertices[poly.firstVertex + (k + 1) % poly.vertexCount];
      ring.push_back({a, true});
      onEdge.clear();
      grid.OnSegment(a, b, eps, onEdge, cells);
      for (const auto& [t, p] : onEdge) ring.push_back({p, false});
      edgeGained[k] = !onEdge.empty();
      out.junctionVertices += onEdge.size();
    }
    // The apex: an original vertex neither of whose edges gained a vertex, else a centre.
    int apex = -1;
    for (uint32_t k = 0, at = 0; k < poly.vertexCount; ++k) {
      if (!edgeGained[k] && !edgeGained[(k + poly.vertexCount - 1) % poly.vertexCount]) {
        apex = int(at);
        break;
      }
      while (++at < ring.size() && !ring[at].original) {
      }
    }
    const bool centre = apex < 0;
    if (centre) {
      D3 c;
      for (uint32_t k = 0; k < poly.vertexCount; ++k) {
        const D3 p = ToD(vertices[poly.firstVertex + k]);
        c = {c.x + p.x, c.y + p.y, c.z + p.z};
      }
      const double inv = 1.0 / double(poly.vertexCount);
      ring.push_back({point3(float(c.x * inv), float(c.y * inv), float(c.z * inv)), false});
      ++out.centreFans;
    }

    // The ring's vertices with their attributes, weighted in the source triangle.
    const auto base = static_cast<uint32_t>(mesh.positions.size());
    const triangle3& tri = triangles[poly.triangle];
    const normalMatrix& nm = normalMatrices[src.instance];
    const bool hasNormals = m.normals.size() == n, hasUv0 = m.uv0.size() == n,
               hasUv1 = m.uv1.size() == n;
    point3 vn[3];
    for (int k = 0; k < 3; ++k)
      vn[k] = hasNormals ? TransformNormal(m.normals[idx[k]], nm) : point3();
    for (const PieceVertex& v : ring) {
      const std::array<double, 3> w = Barycentric(tri, v.p);
      mesh.positions.push_back(v.p);
      auto mix = [&](float a, float b, float c) { return float(w[0] * a + w[1] * b + w[2] * c); };
      if (normals)
        mesh.normals.emplace_back(mix(vn[0].x, vn[1].x, vn[2].x), mix(vn[0].y, vn[1].y, vn[2].y),
                                  mix(vn[0].z, vn[1].z, vn[2].z));
      if (uv0) {
        const uv2 a = hasUv0 ? m.uv0[idx[0]] : uv2{}, b = hasUv0 ? m.uv0[idx[1]] : uv2{},
                  c = hasUv0 ? m.uv0[idx[2]] : uv2{};
        mesh.uv0.push_back({mix(a.u, b.u, c.u), mix(a.v, b.v, c.v)});
      }
      if (uv1) {
        const uv2 a = hasUv1 ? m.uv1[idx[0]] : uv2{}, b = hasUv1 ? m.uv1[idx[1]] : uv2{},
                  c = hasUv1 ? m.uv1[idx[2]] : uv2{};
        mesh.uv1.push_back({mix(a.u, b.u, c.u), mix(a.v, b.v, c.v)});
      }
      if (colors) {
        const color4 &a = m.colors[idx[0]], &b = m.colors[idx[1]], &c = m.colors[idx[2]];
        mesh.colors.emplace_back(mix(a.r, b.r, c.r), mix(a.g, b.g, c.g), mix(a.b, b.b, c.b),
                                 mix(a.a, b.a, c.a));
      }
    }
    // The fan, in the polygon's winding.
    if (centre) {
      const auto count = static_cast<uint32_t>(ring.size() - 1), c = base + count;
      for (uint32_t i = 0; i < count; ++i)
        out.indices.insert(out.indices.end(), {c, base + i, base + (i + 1) % count});
    } else {
      const auto count = static_cast<uint32_t>(ring.size()), a = uint32_t(apex);
      for (uint32_t i = 1; i + 1 < count; ++i)
        out.indices.insert(out.indices.end(),
                           {base + a, base + (a + i) % count, base + (a + i + 1) % count});
    }
  }
  out.firstIndex.push_back(uint32_t(out.indices.size()));
  GIMBAL_CHECK(mesh.positions.size() < size_t(UINT32_MAX));
  out.scene.meshes.push_back(std::move(mesh));
  out.scene.instances.push_back({0, matrix4::Identity});
  out.Unordered();
  out.buildMs =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

namespace {

void Emit(PainterMesh& pm, uint32_t p, Mesh& mesh) {
  const uint32_t first = pm.firstIndex[p], last = pm.firstIndex[p + 1];
  if (first == last) return;
  const int material = pm.material[p];
  if (mesh.ranges.empty() || mesh.ranges.back().material != material)
    mesh.ranges.push_back({uint32_t(mesh.indices.size()), 0, material});
  mesh.indices.insert(mesh.indices.end(), pm.indices.begin() + first, pm.indices.begin() + last);
  mesh.ranges.back().indexCount += last - first;
}

}  // namespace

void PainterMesh::Order(const BspTree& tree, const point3& eye, std::vector<uint32_t>& order,
                        bool frontToBack) {
  if (frontToBack) {
    tree.FrontToBack(eye, order);
  } else {
    tree.BackToFront(eye, order);
  }
  Mesh& mesh = scene.meshes.front();
  mesh.indices.clear();
  mesh.ranges.clear();
  for (const uint32_t p : order) Emit(*this, p, mesh);
}

void PainterMesh::Unordered() {
  Mesh& mesh = scene.meshes.front();
  mesh.indices.clear();
  mesh.ranges.clear();
  for (uint32_t p = 0; p + 1 < firstIndex.size(); ++p) Emit(*this, p, mesh);
}

}  // namespace gimbal
