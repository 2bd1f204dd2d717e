// A peer renderer for tests and benchmarks only: draws a gimbal Scene with Mesa's off-screen
// OpenGL (OSMesa, gallium llvmpipe) through the fixed-function pipeline, so gimbal's software
// rasterizer can be compared with it image by image and timed against it. The gimbal library
// never links this.
//
// How gimbal's Direct3D conventions are carried over to OpenGL:
// - Matrices: a row-vector matrix4 (_11 .. _44) has the same 16 floats in memory as the
//   column-major, column-vector GL matrix of the same transform, so glLoadMatrixf(&m._11) works.
// - Eye space: GL's non-local viewer assumes the viewer looks down -z (eye vector (0, 0, 1)),
//   gimbal's view space looks down +z (gimbal's non-local viewer uses (0, 0, -1)). So the peer
//   mirrors z between the two: modelview = world * view * S and projection = S * P * R with
//   S = diag(1, 1, -1, 1). S cancels in clip space and leaves every dot product of the lighting
//   unchanged; only the constant non-local eye vector now points at the viewer, as in gimbal.
// - Depth: R remaps clip z from [0, w] to [-w, w] (z' = 2z - w), so GL's window depth (with the
//   default glDepthRange(0, 1)) equals gimbal's depth. Depth test GL_LEQUAL (D3D's default
//   D3DCMP_LESSEQUAL), 24-bit depth buffer cleared to 1.
// - Winding: gimbal's front faces are clockwise as the viewer sees them (on its y-down screen).
//   GL's window is y-up, but its bottom row is also shown at the bottom, so the picture and
//   every triangle's visual winding are the same: front faces are clockwise in GL's window too,
//   glFrontFace(GL_CW) (the y flip alone would suggest GL_CCW; that is wrong). Cull::CCW
//   (D3D's default, gimbal's back faces) culls GL_BACK, Cull::CW culls GL_FRONT, Cull::None
//   disables culling.
// - Readback: GL's rows are bottom first; Read() flips them to gimbal's top row first, bytes
//   R, G, B, A as in Image. Alpha is whatever GL computed (material diffuse alpha times texel
//   alpha, the background's alpha where nothing was drawn); no blending, no alpha test.
// - Lights (world space, D3DLIGHT9): positions and directions are given to GL with view * S as
//   modelview, so GL takes them to its eye space. Directional: GL_POSITION = (-direction, 0).
//   Point: (position, 1) with GL_CONSTANT/LINEAR/QUADRATIC_ATTENUATION = attenuation0/1/2. Range is
//   ignored (GL has none): a light reaches everything. Spot: GL_SPOT_DIRECTION = direction,
//   GL_SPOT_CUTOFF = phi / 2 (degrees, at most 90), GL_SPOT_EXPONENT = falloff (0..128). GL's
//   spot factor is max(rho, 0)^exponent inside the cutoff, 0 outside, with no inner cone (theta
//   is unused): it is not D3D's, so tests must not compare spot lights. Per-light ambient,
//   diffuse and specular colours; GL_LIGHT_MODEL_AMBIENT = the global ambient (D3DRS_AMBIENT);
//   GL_SEPARATE_SPECULAR_COLOR (specular added after texturing, as in D3D); GL_NORMALIZE on;
//   one-sided lighting (back faces are lit with their front normal, as in D3D). At most 8.
// - Materials: front ambient, diffuse, specular, emission; GL_SHININESS = power clamped to
//   [0, 128] (GL's limit; D3D allows more). Mesh::colors are not used (no colour material).
// - Texturing: a material with diffuseTexture >= 0 modulates the lit colour with it on unit 0
//   with uv0. gimbal textures are top row first with v = 0 at the top; rows are uploaded in that
//   order (GL's t = 0 is the first row) and uv passes unchanged, so the two agree. Mip levels
//   come from Texture::levels (GL_TEXTURE_MAX_LEVEL limits GL to the levels given);
//   GL_LINEAR_MIPMAP_NEAREST / GL_LINEAR; wrap from Texture::wrapU / wrapV (Repeat: GL_REPEAT,
//   Clamp: GL_CLAMP_TO_EDGE, Mirror: GL_MIRRORED_REPEAT). GL's choice of mip level (its LOD
//   formula) is implementation-defined, so minified textures may differ slightly.
// - Lightmapped materials (lightmap >= 0, Quake III levels): lighting off, colour white; unit 0
//   = the diffuse texture (or white without one), unit 1 = the lightmap with uv1, both
//   GL_MODULATE. The overbright factor is already in the lightmap texels (LoadQuake3).
// - Cut-outs (Material::alphaTest): GL_ALPHA_TEST with GL_GEQUAL 0.5, D3D's ALPHAREF 128.
// - Flat (MesaView::flat): GL_FLAT with the first-vertex provoking convention, which is D3D's
//   D3DSHADE_FLAT: the triangle takes the colour its first vertex got from Gouraud lighting
//   with that vertex's normal. That is not gimbal's flat shading (lit once with the face
//   normal) unless the mesh's vertex normals are the face normals.
// - Meshes without normals get the zero normal: ambient and emissive only (llvmpipe gives no
//   diffuse or specular for it, checked by a test), as gimbal's lighting treats a zero normal.
// - Edges: which pixels an edge running exactly through pixel centres covers is up to each
//   rasterizer, so a few edge pixels may differ from D3D's top-left rule.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "gimbal/io/image.hpp"
#include "gimbal/math/color.hpp"
#include "gimbal/math/matrix4.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal::peers {

struct MesaView {
  matrix4 view;        // world to view (e.g. matrix4::CameraLookAt)
  matrix4 projection;  // gimbal's, depth in [0, 1] (e.g. matrix4::PerspectiveFovLH)
  color4 background = color4::Black;
  // Which screen-space winding to discard, as D3DRS_CULLMODE (CCW: gimbal's back faces).
  enum class Cull { None, CW, CCW } cull = Cull::CCW;
  bool localViewer = true;  // D3DRS_LOCALVIEWER
  bool flat = false;        // GL_FLAT with the first vertex's colour (see above)
};

// One OSMesa context with its own colour buffer. Not copyable; use from one thread at a time
// (each call makes the context current on the calling thread).
class OsmesaRenderer {
 public:
  // threads > 0 sets LP_NUM_THREADS (llvmpipe's rasterizer threads) before the process's first
  // OSMesa context is created. The setting is process-wide and fixed by that first context:
  // asking later for a different count throws std::logic_error. threads = 0 keeps whatever is
  // in effect (by default llvmpipe uses one thread per CPU). Throws std::invalid_argument for a
  // size below 1 and std::runtime_error when OSMesa cannot create or bind the context.
  OsmesaRenderer(int width, int height, int threads = 0);
  ~OsmesaRenderer();
  OsmesaRenderer(const OsmesaRenderer&) = delete;
  OsmesaRenderer& operator=(const OsmesaRenderer&) = delete;
  OsmesaRenderer(OsmesaRenderer&&) noexcept;
  OsmesaRenderer& operator=(OsmesaRenderer&&) noexcept;

  // Copies every mesh the instances use into vertex and index buffers, the materials and the
  // textures (with their mip chains) into GL state, once; Draw then only issues draw calls.
  // Replaces what an earlier Upload stored. Throws std::invalid_argument for an out-of-range
  // mesh, material or texture index, std::runtime_error when GL runs out of memory.
  void Upload(const Scene& scene);
  // World-space D3D lights and the global ambient (D3DRS_AMBIENT). Throws
  // std::invalid_argument for more than 8 lights. Until called there are no lights and the
  // global ambient is black.
  void SetLights(const std::vector<Light>& lights, color4 globalAmbient);
  // Clears, draws every instance, then glFinish; no readback (for timing).
  void Draw(const MesaView& view);
  // The last frame, top row first.
  Image Read() const;
  std::string RendererName() const;  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"

  int Width() const;
  int Height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Peak signal-to-noise ratio in dB over the R, G and B bytes of every pixel:
// 10 log10(255^2 / MSE). +infinity when the images are identical; throws std::invalid_argument
// when their sizes differ.
double Psnr(const Image& a, const Image& b);

}  // namespace gimbal::peers
