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
#include <vector>

#include "gimbal/scene/scene.hpp"

namespace gimbal {

// Brightness as the game shows it. The game (r_mapOverBrightBits 2, r_overBrightBits 1) draws
// lightmaps at 2^(2 - 1) = 2 times their stored bytes with a hue-preserving clamp (`overbright`),
// and unlit surfaces (rgbGen identity, no lightmap stage) at 1 / 2^1 of their texture
// (`identityLight`); then its gamma ramp doubles the whole frame again on the way to the screen:
// out = min(255, 2^overBrightBits * 255 * (c / 255)^(1 / r_gamma)). gimbal's renderer draws the
// first part; the second is shade/image.hpp's ApplyGammaRamp (gimbal render does it for levels).
struct Quake3Options {
  int patchLevel = 6;          // subdivisions per 3x3 patch piece edge, 1..64
  float overbright = 2.0f;     // lightmap multiplier (then a hue-preserving clamp)
  float identityLight = 0.5f;  // unlit (fullbright) surfaces' factor, 1 / 2^overBrightBits
  bool loadTextures = true;    // false: every material gets the shared checker texture
  bool loadShaders = true;     // read scripts/*.shader of the archives (with loadTextures)
};

struct Quake3Stats {
  size_t polygonFaces = 0, meshFaces = 0, patchFaces = 0, billboardFaces = 0, otherFaces = 0;
  size_t patchTriangles = 0;
  // Distinct texture names used by polygon, mesh and patch faces: resolved when a shader script
  // defines the name or an image file of that name decodes, missing when neither (with
  // loadTextures = false every one counts as missing).
  size_t texturesResolved = 0, texturesMissing = 0;
  // Of the resolved names, those a shader defines; and the shaders whose drawn stage names an
  // image that does not decode (they show the checker).
  size_t texturesByShader = 0, shaderImagesMissing = 0;
  // Shader scripts read, the shaders they define (a name defined twice counts once: the first
  // definition wins), and the scripts' warnings ("file:line: what").
  size_t shaderScripts = 0, shadersParsed = 0;
  std::vector<std::string> shaderWarnings;
  // Polygon, mesh and patch faces by how they are drawn (Material): opaque, blended, sky, nodraw.
  size_t opaqueFaces = 0, blendedFaces = 0, skyFaces = 0, nodrawFaces = 0;
  std::map<std::string, size_t> entitiesByClass;
};

// `spec` is "path/level.bsp" or "path/pak.pk3:maps/level.bsp". Archives are searched in this
// order: the map's archive, then the other .pk3 files of its folder (sorted by name); for a
// loose .bsp, the .pk3 files of the folder above maps/, then that folder itself. Shader scripts
// are every scripts/*.shader of each archive, those named by its scripts/shaderlist.txt first in
// that order, the rest by name; the first definition of a name wins. A surface's texture name
// is looked up as a shader, then as an image (name.tga, then name.jpg); see quake3.cpp for how
// a shader becomes a Material. A texture that does not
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
