// Quake III Arena level reader (IBSP version 46): a .bsp file, or an entry inside a .pk3 (ZIP)
// archive, becomes a Scene with one mesh, one material per (texture, lightmap) pair, spawn-point
// cameras, point lights and every entity's key/value fields.
//
// Frame: Quake's Z-up right-handed world becomes gimbal's Y-up left-handed frame by swapping y
// and z. Units stay Quake units (inches); nothing is rescaled.
//
// Winding: the y/z swap is a reflection, but so is the change from a right-handed to a
// left-handed viewer, and the two cancel. Quake III stores front faces clockwise as seen in its
// right-handed frame ((b - a) ^ (c - a) points away from the stored face normal); after the
// swap, plane3(a, b, c) points along the converted normal, which is gimbal's front. The index
// order is therefore kept as stored (verified on real maps by tests/io/quake3_test.cpp).
//
// Mesh layout: vertices of polygon and mesh faces first (each face's vertices copied in face
// order), then the tessellated patch vertices; indices are grouped into one MeshRange per
// material in material order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>

#include "gimbal/scene/scene.hpp"

namespace gimbal {

struct Quake3Options {
  int patchLevel = 6;        // subdivisions per 3x3 patch piece edge, 1..64
  float overbright = 2.0f;   // lightmap multiplier (then a hue-preserving clamp)
  bool loadTextures = true;  // false: every material gets the shared checker texture
};

struct Quake3Stats {
  size_t polygonFaces = 0, meshFaces = 0, patchFaces = 0, billboardFaces = 0, otherFaces = 0;
  size_t patchTriangles = 0;
  // Distinct textures used by polygon, mesh and patch faces, found or not (with
  // loadTextures = false every one counts as missing).
  size_t texturesResolved = 0, texturesMissing = 0;
  std::map<std::string, size_t> entitiesByClass;
};

// `spec` is "path/level.bsp" or "path/pak.pk3:maps/level.bsp". Textures are looked up (name.tga,
// then name.jpg) in the map's archive, then in the other .pk3 files of its folder (sorted by
// name); for a loose .bsp, in the folder above maps/ and its .pk3 files. A texture that does not
// decode, sits in a damaged archive entry, is over 8192 texels on a side, or would take the
// level's decoded textures (with mips) past 1 GiB counts as missing. Throws LoadError for
// any problem with the input.
Scene LoadQuake3(const std::string& spec, const Quake3Options& options = {},
                 Quake3Stats* stats = nullptr);

// Parses BSP bytes already in memory (no texture search: used textures count as missing).
// `name` is used in error messages. For tests and fuzzing.
Scene LoadQuake3FromMemory(const std::string& name, std::span<const uint8_t> bytes,
                           const Quake3Options& options = {}, Quake3Stats* stats = nullptr);

}  // namespace gimbal
