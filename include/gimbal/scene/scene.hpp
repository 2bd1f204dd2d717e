// The scene model every reader fills and every renderer reads: meshes, Direct3D 9 materials
// and lights, cameras, instances and level entities, in gimbal's left-handed frame.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "gimbal/math/aabb3.hpp"
#include "gimbal/math/color.hpp"
#include "gimbal/math/matrix4.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/math/triangle3.hpp"
#include "gimbal/scene/brushes.hpp"

namespace gimbal {

struct uv2 {
  float u = 0.0f, v = 0.0f;
};

enum class WrapMode { Repeat, Clamp, Mirror };

// RGBA8 texels, row-major from the top row, with the mip chain (level 0 first).
struct Texture {
  struct Level {
    int width = 0, height = 0;
    std::vector<uint32_t> texels;  // 0xAABBGGRR (bytes R, G, B, A in memory)
  };
  std::string name;
  std::vector<Level> levels;
  WrapMode wrapU = WrapMode::Repeat, wrapV = WrapMode::Repeat;

  int Width() const { return levels.empty() ? 0 : levels[0].width; }
  int Height() const { return levels.empty() ? 0 : levels[0].height; }
  // Rebuilds levels 1.. from level 0 by 2x2 box filtering down to 1x1.
  void BuildMips();
};

// How a surface's colour s combines with the colour d already behind it (Quake III's blendFunc),
// per channel: Opaque s; Add s + d (GL_ONE, GL_ONE); Multiply s * d (GL_DST_COLOR, GL_ZERO);
// Alpha s * a + d * (1 - a) with a the surface's alpha (GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA).
enum class BlendMode { Opaque, Add, Multiply, Alpha };

// The Direct3D 9 material (D3DMATERIAL9) plus the textures and ray-tracer flags.
struct Material {
  std::string name;
  color4 diffuse{0.8f, 0.8f, 0.8f, 1.0f};
  color4 ambient{0.8f, 0.8f, 0.8f, 1.0f};
  color4 specular{0.0f, 0.0f, 0.0f, 1.0f};
  color4 emissive{0.0f, 0.0f, 0.0f, 1.0f};
  float power = 0.0f;       // specular exponent
  int diffuseTexture = -1;  // index into Scene::textures, -1 for none
  int lightmap = -1;        // index into Scene::textures, sampled with the second UV set
  // Cut-out texture (D3DRS_ALPHATESTENABLE with ALPHAREF 128, GREATEREQUAL): pixels whose
  // diffuse texel alpha is below one half are not drawn at all.
  bool alphaTest = false;
  bool mirror = false;  // ray tracer: perfect reflection
  float reflectivity = 0.0f;
  bool transparent = false;  // ray tracer: refraction with `ior`
  float ior = 1.5f;
  // Blended surfaces are drawn after the opaque ones, far to near, depth-tested against them
  // without writing depth (the rasterizer).
  BlendMode blend = BlendMode::Opaque;
  bool twoSided = false;  // seen from both sides: never back-face culled
  // Never drawn (Quake III's clip, caulk, trigger and hint surfaces, fog volumes): the geometry
  // stays in the mesh (collision, counts) but renderers skip it.
  bool nodraw = false;
  // Shows the sky (Quake III's surfaceparm sky): drawn unlit with its texture, never lit as a
  // wall; a renderer may draw an environment there instead.
  bool sky = false;
  // With `sky`: a cube map around the eye that renderers draw by view direction instead of the
  // texture coordinates (shade/cube_map.hpp: faces +x, -x, +y, -y, +z, -z); indices into
  // Scene::textures, all six or none (-1).
  std::array<int, 6> skyFaces{-1, -1, -1, -1, -1, -1};
};

// Triangles sharing one material: indices [firstIndex, firstIndex + indexCount).
struct MeshRange {
  uint32_t firstIndex = 0;
  uint32_t indexCount = 0;
  int material = -1;  // index into Scene::materials
};

// Indexed triangles; attribute arrays are empty or as long as `positions`. Triangles are
// clockwise as seen from their front (Direct3D's convention).
struct Mesh {
  std::string name;
  std::vector<point3> positions;
  std::vector<point3> normals;
  std::vector<uv2> uv0;  // texture coordinates
  std::vector<uv2> uv1;  // lightmap coordinates
  std::vector<color4> colors;
  std::vector<uint32_t> indices;  // three per triangle
  std::vector<MeshRange> ranges;

  size_t TriangleCount() const { return indices.size() / 3; }
  aabb3 Bounds() const { return aabb3::FromPoints(positions); }
};

enum class LightType { Directional, Point, Spot };

// D3DLIGHT9: `direction` is the way the light travels; theta and phi are the full inner and
// outer cone angles in radians.
struct Light {
  LightType type = LightType::Directional;
  color4 diffuse = color4::White;
  color4 specular = color4::White;
  color4 ambient = color4::Black;
  point3 position;
  point3 direction{0.0f, 0.0f, 1.0f};
  float range = 1e30f;
  float attenuation0 = 1.0f, attenuation1 = 0.0f, attenuation2 = 0.0f;
  float theta = 0.5f, phi = 1.0f, falloff = 1.0f;
};

// The seed's camera: horizontal field of view in radians.
struct Camera {
  std::string name;
  point3 eye{0.0f, 0.0f, -5.0f};
  point3 target;
  point3 up{0.0f, 1.0f, 0.0f};
  float fovX = 1.5707964f;
  float zNear = 0.1f, zFar = 1000.0f;
};

struct Instance {
  int mesh = -1;  // index into Scene::meshes
  matrix4 world;
};

// A level's key/value record ("classname" first among them for Quake III entities).
struct Entity {
  std::map<std::string, std::string> fields;
  const std::string* Find(const std::string& key) const {
    const auto it = fields.find(key);
    return it == fields.end() ? nullptr : &it->second;
  }
};

struct Scene {
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Instance> instances;
  std::vector<Light> lights;
  std::vector<Camera> cameras;
  std::vector<Entity> entities;
  color4 ambient{0.2f, 0.2f, 0.2f, 1.0f};  // D3DRS_AMBIENT
  // A level's collision world (brushes.hpp), in the world frame; empty for other scenes.
  // Append keeps this scene's and drops the other's.
  BrushWorld collision;

  size_t VertexCount() const;
  // Moves `other`'s meshes, materials, textures, lights, cameras and entities into this scene
  // (re-indexed), placing its instances under `world` (lights and cameras transformed too).
  void Append(Scene&& other, const matrix4& world = matrix4::Identity);
  size_t TriangleCount() const;  // over instances (each instance counts its mesh)
  aabb3 Bounds() const;          // of every instance in world space
  // Every instance's triangles in world space, instance after instance, each mesh's in index
  // order (what BSP trees and collision build from).
  std::vector<triangle3> WorldTriangles() const;
};

}  // namespace gimbal
