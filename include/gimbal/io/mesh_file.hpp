// Mesh file reader: OBJ, PLY, 3DS, glTF/GLB, FBX, STL, COLLADA and OFF files, read through
// Assimp, become a Scene with one Mesh per Assimp mesh, one Instance per node reference,
// Direct3D 9 materials and their diffuse textures, all in gimbal's left-handed frame.
//
// Frame: Assimp hands over right-handed, Y-up data whose front faces are counter-clockwise.
// gimbal is left-handed, Y-up, with clockwise front faces. Positions and normals get z negated
// (S = diag(1, 1, -1)), and node transforms M (row-vector form) become S * M * S.
//
// Winding: each triangle (a, b, c) is stored as (a, c, b). Negating z reflects the data, but
// the change from a right-handed to a left-handed viewer is a reflection too, and the two
// cancel: a front face that Assimp's viewer sees counter-clockwise is still seen
// counter-clockwise by gimbal's viewer after the conversion (the picture on screen is the
// same). In numbers: ((Sb - Sa) ^ (Sc - Sa)) = det(S) S ((b - a) ^ (c - a)) = -S n, the
// reflected outward normal turned inward. gimbal's fronts are clockwise, so the order is
// reversed, which makes plane3(a, c, b) point along S n, outward. (The rule "negate z and keep
// the order" would leave every model inside out; tests/io/mesh_file_test.cpp checks an outward
// counter-clockwise OBJ cube.) Assimp's aiProcess_MakeLeftHanded | aiProcess_FlipWindingOrder
// would do the same; it is done here so the rule is in one visible place. A node transform
// that itself mirrors (negative determinant) is passed through as is: whoever draws such an
// instance must flip its culling.
//
// Texture coordinates: Assimp's v grows upward from the image's bottom row; gimbal's textures
// store the top row first, so v' = 1 - v. The first two UV sets fill uv0 and uv1, the first
// vertex colour set fills colors.
//
// Materials: diffuse, ambient, specular and emissive colours, shininess as the power, opacity as
// the diffuse alpha. The specular colour is scaled by the shininess strength when the file has
// one, and a shininess of 0 (no highlight, in OBJ, 3DS and the formats Assimp maps the same way)
// gives a black specular: Direct3D would raise N.H to the power 0 and light every pixel fully.
//
// Normals: meshes without normals (with generateNormals) get angle-weighted vertex normals
// computed here. Faces around a shared position only smooth together when their normals are
// within creaseAngleDegrees, so a cube's 90-degree edges stay hard (24 distinct normals) while
// a tessellated sphere is smooth. Vertices are split where needed.
//
// Points and lines are dropped (aiProcess_SortByPType) and not counted as triangles. Files
// larger than 1 GiB are refused before reading.
#pragma once

#include <cstddef>
#include <string>

#include "gimbal/scene/scene.hpp"

namespace gimbal {

struct MeshFileOptions {
  float creaseAngleDegrees = 60.0f;  // faces further apart than this meet at a hard edge
  bool generateNormals = true;       // for meshes the file gives no normals
};

struct MeshFileStats {
  std::string format;  // Assimp's importer description, e.g. "Wavefront Object Importer"
  // Over the Scene's meshes (each counted once, not per instance); vertices after any splits
  // made by normal generation.
  size_t meshes = 0, vertices = 0, triangles = 0, materials = 0;
  // Distinct diffuse texture references found and decoded, or missing / undecodable.
  size_t texturesResolved = 0, texturesMissing = 0;
  size_t pointsAndLinesDropped = 0;  // point and line primitives skipped
  bool normalsGenerated = false;     // true when any mesh got generated normals
};

// Throws LoadError naming `path` for any problem: unreadable or oversized file, Assimp's parse
// error, NaN or infinite coordinates, indices out of range, or no triangles at all.
Scene LoadMeshFile(const std::string& path, const MeshFileOptions& options = {},
                   MeshFileStats* stats = nullptr);

// Writes `mesh` as a Wavefront OBJ (.obj) or a binary little-endian PLY (.ply), chosen by the
// extension in any letter case: positions, the normals when the mesh has them, and triangles by
// index (no texture coordinates, colours or materials). The file is in the right-handed frame
// LoadMeshFile reads, the inverse of its conversion: z negated and each triangle (a, b, c)
// written as (a, c, b), so that loading it gives back the same positions and the same windings.
// Floats are written so that they read back to the same bits (OBJ: 9 significant digits). Throws
// LoadError naming `path` for another extension, indices out of range, or a failed write.
void WriteMeshFile(const std::string& path, const Mesh& mesh);

// True for .obj .ply .3ds .gltf .glb .fbx .stl .dae .off, in any letter case.
bool IsMeshFileExtension(const std::string& path);

}  // namespace gimbal
