// Primitive mesh generators (see primitives.hpp for the shapes and their parameterizations).
#include "gimbal/scene/primitives.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "gimbal/core/check.hpp"
#include "gimbal/math/scalar.hpp"

namespace gimbal {
namespace {

struct GridVertex {
  point3 position, normal;
  uv2 uv;
};

bool PositiveFinite(float x) { return std::isfinite(x) && x > 0.0f; }

// Angle of column `column` of `count` around a circle. The last column wraps to exactly 0 so a
// seam's duplicate vertices get bit-identical positions (kTwoPi is not exactly 2 pi).
float RingAngle(float column, int count) {
  return column >= static_cast<float>(count) ? 0.0f : kTwoPi * column / static_cast<float>(count);
}

void AddTriangle(Mesh& m, uint32_t a, uint32_t b, uint32_t c) {
  m.indices.push_back(a);
  m.indices.push_back(b);
  m.indices.push_back(c);
}

void AddVertex(Mesh& m, const GridVertex& v) {
  m.positions.push_back(v.position);
  m.normals.push_back(v.normal.Normalized());
  m.uv0.push_back(v.uv);
}

// Adds a (rows + 1) x (cols + 1) vertex grid, vertexAt(i, column) for row i and column j, and
// two triangles per cell. The front faces the side of dP/dj ^ dP/di (j across, i down).
// A first or last row that collapses to a point (a pole or an apex) gets one vertex per cell,
// asked for at column j + 0.5, and one triangle per cell instead of a degenerate pair.
template <typename VertexAt>
void AddGrid(Mesh& m, int rows, int cols, bool firstRowIsPoint, bool lastRowIsPoint,
             VertexAt vertexAt) {
  std::vector<uint32_t> rowStart(rows + 1);
  for (int i = 0; i <= rows; ++i) {
    rowStart[i] = static_cast<uint32_t>(m.positions.size());
    const bool point = (i == 0 && firstRowIsPoint) || (i == rows && lastRowIsPoint);
    if (point) {
      for (int j = 0; j < cols; ++j) AddVertex(m, vertexAt(i, static_cast<float>(j) + 0.5f));
    } else {
      for (int j = 0; j <= cols; ++j) AddVertex(m, vertexAt(i, static_cast<float>(j)));
    }
  }
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      // Cell corners a b / c d; the boundary a -> b -> d -> c keeps one orientation.
      const uint32_t a = rowStart[i] + j, b = rowStart[i] + j + 1;
      const uint32_t c = rowStart[i + 1] + j, d = rowStart[i + 1] + j + 1;
      if (i == 0 && firstRowIsPoint) {
        AddTriangle(m, a, d, c);  // a is the point vertex of this cell
      } else if (i == rows - 1 && lastRowIsPoint) {
        AddTriangle(m, a, b, c);  // c is the point vertex of this cell
      } else {
        AddTriangle(m, a, b, c);
        AddTriangle(m, b, d, c);
      }
    }
  }
}

// The ring vertex shared by a side and its cap (one formula, so they meet bit for bit).
point3 RingPoint(float radius, float y, int column, int segments) {
  const float angle = RingAngle(static_cast<float>(column), segments);
  return {radius * std::cos(angle), y, radius * std::sin(angle)};
}

// A flat disc at height y facing +y (up) or -y, as a fan around its centre.
void AddCap(Mesh& m, float radius, float y, int segments, bool up) {
  const point3 normal(0.0f, up ? 1.0f : -1.0f, 0.0f);
  const uint32_t centre = static_cast<uint32_t>(m.positions.size());
  AddVertex(m, {{0.0f, y, 0.0f}, normal, {0.5f, 0.5f}});
  for (int j = 0; j < segments; ++j) {
    const point3 p = RingPoint(radius, y, j, segments);
    // Planar mapping; mirrored below so the texture reads the same way from outside.
    const float s = p.x / radius, t = p.z / radius;
    AddVertex(m, {p, normal, {0.5f + 0.5f * s, 0.5f - 0.5f * (up ? t : -t)}});
  }
  for (int j = 0; j < segments; ++j) {
    const uint32_t r0 = centre + 1 + j, r1 = centre + 1 + (j + 1) % segments;
    if (up)
      AddTriangle(m, centre, r1, r0);
    else
      AddTriangle(m, centre, r0, r1);
  }
}

// A parameter k / n; kept as integers so that a border shared by two patches, even one they run
// along in opposite directions, is evaluated bit for bit alike.
struct Param {
  int k, n;
};

struct CurvePoint {
  point3 at, tangent;
};

// Symmetric in a and b at the midpoint, and exact when a == b.
point3 Mix(const point3& a, const point3& b, float t) {
  return t == 0.5f ? (a + b) * 0.5f : Lerp(a, b, t);
}

// A cubic Bezier curve's point and derivative by de Casteljau. The ends are exact, the curve
// reversed at n - k gives the same point, and equal control points stay equal (a collapsed row
// stays one point with a zero derivative).
CurvePoint Cubic(const point3* p, Param t) {
  if (2 * t.k > t.n) {
    const point3 reversed[4] = {p[3], p[2], p[1], p[0]};
    const CurvePoint c = Cubic(reversed, {t.n - t.k, t.n});
    return {c.at, -c.tangent};
  }
  if (t.k == 0) return {p[0], (p[1] - p[0]) * 3.0f};
  const float f = static_cast<float>(t.k) / static_cast<float>(t.n);
  const point3 q0 = Mix(p[0], p[1], f), q1 = Mix(p[1], p[2], f), q2 = Mix(p[2], p[3], f);
  const point3 r0 = Mix(q0, q1, f), r1 = Mix(q1, q2, f);
  return {Mix(r0, r1, f), (r1 - r0) * 3.0f};
}

struct PatchPoint {
  point3 position, dPdu, dPdv;
};
// Control point (i, j) is row i along u, column j along v.
PatchPoint EvaluatePatch(const std::array<point3, 16>& control, Param u, Param v) {
  point3 rows[4], rowTangents[4];
  for (int i = 0; i < 4; ++i) {
    const CurvePoint c = Cubic(&control[static_cast<size_t>(4 * i)], v);
    rows[i] = c.at;
    rowTangents[i] = c.tangent;
  }
  const CurvePoint across = Cubic(rows, u);
  return {across.at, across.tangent, Cubic(rowTangents, u).at};
}

// dP/du ^ dP/dv, unit length; it faces outward on every teapot patch (Newell's data turned
// Y-up). Zero where it degenerates: a derivative vanishes (a collapsed row) or the two are
// parallel.
point3 SurfaceNormal(const PatchPoint& p) {
  const point3 n = p.dPdu ^ p.dPdv;
  const bool valid = n.Mag() > 1e-6f * p.dPdu.Mag() * p.dPdv.Mag() && IsFinite(n);
  return valid ? n.Normalized() : point3::Zero;
}

// The normal at a degenerate grid point, taken a little way toward the patch's centre: 1/1000,
// then 1/100, then 1/10 of a grid cell; +y is the last resort.
point3 NormalNear(const std::array<point3, 16>& control, Param u, Param v) {
  for (int step : {1, 10, 100}) {
    auto inward = [&](Param t) {
      return Param{1000 * t.k + (2 * t.k > t.n ? -step : step), 1000 * t.n};
    };
    const point3 n = SurfaceNormal(EvaluatePatch(control, inward(u), inward(v)));
    if (n != point3::Zero) return n;
  }
  return point3::UnitY;
}

void Finish(Mesh& m, const char* name, int material) {
  m.name = name;
  m.ranges.push_back({0, static_cast<uint32_t>(m.indices.size()), material});
}

}  // namespace

Mesh Sphere(float radius, int slices, int stacks, int material) {
  GIMBAL_CHECK(PositiveFinite(radius));
  GIMBAL_CHECK(slices >= 3 && stacks >= 2);
  Mesh m;
  AddGrid(m, stacks, slices, true, true, [&](int i, float column) {
    GridVertex v;
    v.uv = {column / static_cast<float>(slices),
            static_cast<float>(i) / static_cast<float>(stacks)};
    if (i == 0 || i == stacks) {
      v.normal = {0.0f, i == 0 ? 1.0f : -1.0f, 0.0f};  // exact poles
    } else {
      const float theta = kPi * static_cast<float>(i) / static_cast<float>(stacks);
      const float phi = RingAngle(column, slices);
      const float s = std::sin(theta);
      v.normal = {s * std::cos(phi), std::cos(theta), s * std::sin(phi)};
    }
    v.position = v.normal * radius;
    return v;
  });
  Finish(m, "sphere", material);
  return m;
}

Mesh Box(const point3& halfExtents, int material) {
  GIMBAL_CHECK(PositiveFinite(halfExtents.x) && PositiveFinite(halfExtents.y) &&
               PositiveFinite(halfExtents.z));
  const point3 normals[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  Mesh m;
  for (const point3& n : normals) {
    // Across u and down v with u ^ v = n, so the grid's front is the outside; sides run
    // horizontally with v pointing down, top and bottom with u along +x.
    const point3 u = n.y != 0.0f ? point3::UnitX : (n ^ point3::UnitY);
    const point3 v = n ^ u;
    AddGrid(m, 1, 1, false, false, [&](int i, float column) {
      const float s = 2.0f * column - 1.0f, t = 2.0f * static_cast<float>(i) - 1.0f;
      return GridVertex{Mul(n + u * s + v * t, halfExtents), n, {column, static_cast<float>(i)}};
    });
  }
  Finish(m, "box", material);
  return m;
}

Mesh Torus(float majorRadius, float minorRadius, int majorSegments, int minorSegments,
           int material) {
  GIMBAL_CHECK(PositiveFinite(majorRadius) && PositiveFinite(minorRadius));
  GIMBAL_CHECK(minorRadius < majorRadius);
  GIMBAL_CHECK(majorSegments >= 3 && minorSegments >= 3);
  Mesh m;
  // Rows around y, columns around the tube: d/dtube ^ d/dmajor points out of the tube.
  AddGrid(m, majorSegments, minorSegments, false, false, [&](int i, float column) {
    const float alpha = RingAngle(static_cast<float>(i), majorSegments);
    const float beta = RingAngle(column, minorSegments);
    const point3 radial(std::cos(alpha), 0.0f, std::sin(alpha));
    const point3 normal = radial * std::cos(beta) + point3::UnitY * std::sin(beta);
    return GridVertex{radial * majorRadius + normal * minorRadius,
                      normal,
                      {static_cast<float>(i) / static_cast<float>(majorSegments),
                       column / static_cast<float>(minorSegments)}};
  });
  Finish(m, "torus", material);
  return m;
}

Mesh Plane(float width, float depth, int divisionsX, int divisionsZ, int material) {
  GIMBAL_CHECK(PositiveFinite(width) && PositiveFinite(depth));
  GIMBAL_CHECK(divisionsX >= 1 && divisionsZ >= 1);
  Mesh m;
  // Columns along +x, rows from +z to -z: +x ^ -z = +y.
  AddGrid(m, divisionsZ, divisionsX, false, false, [&](int i, float column) {
    const float u = column / static_cast<float>(divisionsX);
    const float v = static_cast<float>(i) / static_cast<float>(divisionsZ);
    return GridVertex{{(u - 0.5f) * width, 0.0f, (0.5f - v) * depth}, point3::UnitY, {u, v}};
  });
  Finish(m, "plane", material);
  return m;
}

Mesh Cylinder(float radius, float height, int segments, int material) {
  GIMBAL_CHECK(PositiveFinite(radius) && PositiveFinite(height));
  GIMBAL_CHECK(segments >= 3);
  const float top = 0.5f * height, bottom = -0.5f * height;
  Mesh m;
  // Columns around y from +x toward +z, rows from the top down: +z ^ -y = +x, outward.
  AddGrid(m, 1, segments, false, false, [&](int i, float column) {
    const int j = static_cast<int>(column);
    const point3 p = RingPoint(radius, i == 0 ? top : bottom, j, segments);
    return GridVertex{
        p, {p.x, 0.0f, p.z}, {column / static_cast<float>(segments), static_cast<float>(i)}};
  });
  AddCap(m, radius, top, segments, true);
  AddCap(m, radius, bottom, segments, false);
  Finish(m, "cylinder", material);
  return m;
}

Mesh Cone(float radius, float height, int segments, int material) {
  GIMBAL_CHECK(PositiveFinite(radius) && PositiveFinite(height));
  GIMBAL_CHECK(segments >= 3);
  const float top = 0.5f * height, bottom = -0.5f * height;
  Mesh m;
  // As the cylinder's side, with the first row collapsed to the apex. The slope normal of a
  // side line at angle phi is (h cos phi, r, h sin phi) / |...|.
  AddGrid(m, 1, segments, true, false, [&](int i, float column) {
    const float phi = RingAngle(column, segments);
    const point3 normal(height * std::cos(phi), radius, height * std::sin(phi));
    const point3 p = i == 0 ? point3(0.0f, top, 0.0f)
                            : RingPoint(radius, bottom, static_cast<int>(column), segments);
    return GridVertex{p, normal, {column / static_cast<float>(segments), static_cast<float>(i)}};
  });
  AddCap(m, radius, bottom, segments, false);
  Finish(m, "cone", material);
  return m;
}

Mesh Teapot(float size, int tessellation, int material) {
  GIMBAL_CHECK(PositiveFinite(size));
  GIMBAL_CHECK(tessellation >= 2 && tessellation <= 1024);
  const int n = tessellation, side = n + 1;
  Mesh m;
  std::vector<GridVertex> grid(static_cast<size_t>(side * side));
  std::vector<uint32_t> index(grid.size());
  for (int patch = 0; patch < kTeapotPatchCount; ++patch) {
    const std::array<point3, 16> control = TeapotPatch(patch, size);
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; j <= n; ++j) {
        const Param u{i, n}, v{j, n};
        const PatchPoint p = EvaluatePatch(control, u, v);
        point3 normal = SurfaceNormal(p);
        if (normal == point3::Zero) normal = NormalNear(control, u, v);
        grid[static_cast<size_t>(i * side + j)] = {p.position,
                                                   normal,
                                                   {static_cast<float>(j) / static_cast<float>(n),
                                                    static_cast<float>(i) / static_cast<float>(n)}};
      }
    }
    // Vertices are added when a kept triangle first uses them, so the corner left alone by the
    // dropped triangles at a collapsed row is not added at all.
    std::fill(index.begin(), index.end(), UINT32_MAX);
    auto vertex = [&](int i, int j) {
      const size_t k = static_cast<size_t>(i * side + j);
      if (index[k] == UINT32_MAX) {
        index[k] = static_cast<uint32_t>(m.positions.size());
        AddVertex(m, grid[k]);
      }
      return index[k];
    };
    auto triangle = [&](int ia, int ja, int ib, int jb, int ic, int jc) {
      const point3& a = grid[static_cast<size_t>(ia * side + ja)].position;
      const point3& b = grid[static_cast<size_t>(ib * side + jb)].position;
      const point3& c = grid[static_cast<size_t>(ic * side + jc)].position;
      if (((b - a) ^ (c - a)) == point3::Zero) return;  // zero area: a collapsed row
      const uint32_t va = vertex(ia, ja), vb = vertex(ib, jb), vc = vertex(ic, jc);
      AddTriangle(m, va, vb, vc);
    };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        // Corners a = (i, j), b = (i, j + 1), c = (i + 1, j), d = (i + 1, j + 1): a, c, b is
        // clockwise seen from the side dP/du ^ dP/dv points to.
        triangle(i, j, i + 1, j, i, j + 1);
        triangle(i, j + 1, i + 1, j, i + 1, j + 1);
      }
    }
  }
  Finish(m, "teapot", material);
  return m;
}

}  // namespace gimbal
