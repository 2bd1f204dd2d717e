// The painter's algorithm over a polygon BSP tree: the tree's pieces as one mesh in world space,
// and per eye their triangles listed farthest first, to be drawn in that order without a depth
// test (RenderOptions::depthTest = false): each pixel then shows the nearest surface, as the
// z-buffer would, but where two surfaces tie (coplanar ones: decals).
//
// The piece mesh: each piece (BspTree::Polygon, a convex part of a source triangle) keeps its
// source triangle's material (the MeshRange holding it) and takes its vertices' attributes
// (normals through the instance's normal matrix, uv0, uv1, colours) from the source triangle's
// vertices, weighted by each piece vertex's barycentric coordinates in it. A source mesh without
// normals or texture coordinates gives zeros, as the renderer reads them; colours are kept only
// when every instanced mesh has them (otherwise none, as a mesh without them is drawn).
//
// No cracks: the two pieces of a cut share their split vertex bit for bit, but a neighbour in
// another subtree keeps its edge whole where the cut triangle has a new vertex on it (a
// T-junction), which snapping to the sub-pixel grid can open into a crack. So every piece edge
// takes the split vertices of other pieces that lie on it (within a quarter of the tree's
// Epsilon(), found through a uniform grid of the vertices), and both sides of every edge then
// have the same vertices. The source's own corners are left out: its own T-junctions stay.
// A piece is fanned from a vertex neither of whose edges gained one (so that every part of its
// edges is a side of one triangle, as the neighbour's are), or, where every vertex has such an
// edge, from an added centre vertex.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

struct PainterMesh {
  // One mesh (the pieces) with one instance at the identity; the source scene's materials,
  // textures, lights, cameras and ambient. Order() rewrites the mesh's indices and ranges.
  Scene scene;
  // Per tree polygon: its triangles' indices, [firstIndex[p], firstIndex[p + 1]) of `indices`,
  // and its material (MeshRange::material).
  std::vector<uint32_t> firstIndex;
  std::vector<uint32_t> indices;
  std::vector<int> material;
  size_t junctionVertices = 0;  // vertices inserted on other pieces' edges
  size_t centreFans = 0;        // pieces fanned from an added centre
  double buildMs = 0.0;

  // From a tree built from `source` (BspTree::Build(source); checked).
  static PainterMesh Build(const Scene& source, const BspTree& tree);
  // The mesh's indices in the tree's back-to-front order from `eye` (BspTree::BackToFront; with
  // frontToBack, FrontToBack's), with one MeshRange per run of consecutive triangles of the same
  // material. `order` is scratch.
  void Order(const BspTree& tree, const point3& eye, std::vector<uint32_t>& order,
             bool frontToBack = false);
  // The indices in polygon order (any order does for a z-buffered drawing).
  void Unordered();
};

}  // namespace gimbal
