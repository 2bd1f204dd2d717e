// The Whitted ray tracer: camera rays through an Accel (accel.hpp), shaded with the same Direct3D
// 9 lighting, texture sampling and view as the rasterizer, plus what only rays can do: a shadow
// ray per light, mirror reflection and refraction, ambient occlusion.
//
// What a camera sample sees:
//  - The ray through the point (x, y) of the full frame comes from CameraRay (shade/view.hpp), so
//    a traced frame and a rasterized one of the same View line up pixel for pixel; its direction
//    is normalised, so that t is the Euclidean distance from the eye (the depth output).
//  - At the first hit, the material (the mesh range's, or the default Material) is lit as the
//    rasterizer's Phong model lights it: in view space, with the vertex normals and view-space
//    positions interpolated by the hit's barycentrics (normalised), the mesh's vertex colours as
//    the diffuse colour where it has them, LightPoint, then Combine with the diffuse texture's
//    filtered texel. Lightmapped materials show texture * lightmap (ModulateTexels) and are not
//    lit. A mesh without normals is lit with its face normal (the rasterizer: unlit). Both sides
//    of a triangle are seen; the back side is lit with its normals turned to face the ray.
//  - Textures are sampled with SampleTexel, its mip level from the footprint of one pixel:
//    camera rays by their ray differentials on the triangle's plane (the derivatives the
//    rasterizer computes analytically), reflected and refracted rays by a cone of the pixel's
//    spread angle over the length of the path.
//  - Cut-outs (Material::alphaTest): where the diffuse texel's alpha is below one half, the ray
//    passes on (camera, reflected, refracted and shadow rays alike).
//  - Shadows: before a light is summed, a ray from the point toward it (to a point or spot light's
//    position; to infinity against a directional one) asks IntersectP whether anything blocks it;
//    a blocked light gives no diffuse or specular light, its ambient stays. Every surface casts
//    shadows, glass too.
//  - Mirrors: a material with `reflectivity` r > 0 (or `mirror` with r = 0, taken as 1) shows
//    (1 - r) * its own colour + r * the colour the mirrored ray brings back.
//  - Glass (`transparent`): F * reflected + (1 - F) * refracted + its specular highlight, F the
//    exact Fresnel reflectance of unpolarised light for `ior` against vacuum (entering through a
//    front face, leaving through a back face), all reflected past the critical angle (total
//    internal reflection). The refracted ray is not tinted.
//  - Reflected and refracted rays go at most `maxDepth` bounces deep; a mirror or glass surface
//    hit with no bounce left shows its own lit colour. A ray that hits nothing brings back the
//    background colour.
// The colour channels are each the weighted sum of saturated colours, so within [0, 1]; the alpha
// is the first surface's (its diffuse alpha times its texel's), as the rasterizer writes it, 1 for
// glass with a bounce left (it is seen through by its refracted ray), and the background's for a
// miss. Pixels are packed to 8 bits as the rasterizer does
// (Image::PackRgba8): linear values, no sRGB curve.
//
// Samples: one sample per pixel goes through the pixel's centre (the rasterizer's sample); N > 1
// are stratified over a rows x cols grid (rows the largest divisor of N not above sqrt(N)), one
// jittered sample per cell, from a random stream seeded by the pixel's position in the full frame.
// The box filter averages samples inside the pixel; the tent filter (1 - |dx|)(1 - |dy|) over
// two pixels' width places the same stratified samples by the tent's inverse distribution, with
// equal weights. The image is therefore the same for any thread count, tile size or crop.
//
// Degenerate input is no error: the accelerator never hits triangles that are not finite or have
// no area, a scene with no triangles shows the background, and a colour, depth, normal or
// occlusion value that is not finite (from coordinates near float's limits) is written as 0.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>

#include "gimbal/math/color.hpp"
#include "gimbal/rt/accel.hpp"
#include "gimbal/scene/scene.hpp"
#include "gimbal/shade/image.hpp"
#include "gimbal/shade/lighting.hpp"
#include "gimbal/shade/view.hpp"

namespace gimbal {

// The outputs (arbitrary output variables) a frame can fill; flags, or-ed together.
enum TraceAov : uint32_t {
  kAovColor = 1u << 0,     // Image: the shaded colour
  kAovDepth = 1u << 1,     // 1 channel: distance from the eye to the first hit, 0 for a miss
  kAovNormal = 1u << 2,    // 3 channels: the world-space unit shading normal facing the eye
  kAovTriangle = 1u << 3,  // 1 channel: the triangle's index among all instances', -1 for a miss
  kAovAo = 1u << 4,        // 1 channel: ambient occlusion, the unoccluded fraction, 0 for a miss
};

enum class PixelFilter { Box, Tent };

// A rectangle of the full frame in pixels, [x0, x1) x [y0, y1).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int Width() const { return x1 - x0; }
  int Height() const { return y1 - y0; }
};

struct TraceOptions {
  int width = 1280, height = 720;  // of the full frame
  int threads = 0;                 // 0: AvailableCores()
  uint32_t aovs = kAovColor;
  // Samples per pixel for the colour. Depth, normal, triangle and occlusion come from the ray
  // through the pixel's centre whatever the count.
  int samples = 1;
  PixelFilter filter = PixelFilter::Box;
  int maxDepth = 5;     // reflection and refraction bounces; 0: none
  bool shadows = true;  // false: every light reaches every point it faces
  color4 background = color4::Black;
  LightingOptions lighting;
  bool textures = true;  // diffuse textures and lightmaps (cut-outs need them)
  // The part of each camera ray that counts, as distances from the eye.
  float tMin = 0.0f, tMax = std::numeric_limits<float>::infinity();
  int aoSamples = 16;  // cosine-weighted rays per pixel, stratified
  // How far occluders count; infinity: any distance.
  float aoRadius = std::numeric_limits<float>::infinity();
  // Only this part of the frame is traced, into images of its size; unset: the whole frame.
  std::optional<PixelRect> crop;
  int tileSize = 16;  // square tiles, the unit of work shared by the threads
};

// The outputs of a frame, each sized to the crop (or the frame) when its AOV is asked for and
// left empty otherwise. Tiles a cancelled frame did not finish hold 0 in every output.
struct TraceImages {
  Image color;
  ImageF depth, normal, triangle, ao;
};

// Rays of one frame by kind; each Intersect or IntersectP call counts as one ray.
struct TraceRayCounts {
  size_t primary = 0;  // camera rays
  size_t hits = 0;     // camera rays that hit something (after cut-outs)
  size_t shadow = 0;
  size_t reflection = 0;
  size_t refraction = 0;
  size_t ao = 0;
  size_t passThrough = 0;  // continuations past cut-out texels
  size_t Total() const { return primary + shadow + reflection + refraction + ao + passThrough; }
};

struct TraceStats {
  TraceRayCounts rays;
  int tiles = 0, tilesDone = 0;  // all tiles stop being started once the frame is cancelled
  bool Complete() const { return tilesDone == tiles; }
  double ms = 0.0;  // wall time of the frame
};

// Watching a frame from outside: `progress` is called after each finished tile with the tiles
// done and the total (from the pool's threads, one call at a time); once `cancel` reads true, no
// tile is started and tiles in progress are abandoned between rows.
struct TraceControl {
  std::function<void(int done, int total)> progress;
  const std::atomic<bool>* cancel = nullptr;
};

class Tracer {
 public:
  // Checks (GIMBAL_CHECK) a frame size in [1, 16384] each way, a crop inside it and not empty,
  // samples, aoSamples and tileSize of at least 1, maxDepth >= 0 and aoRadius > 0.
  explicit Tracer(const TraceOptions& options);
  ~Tracer();
  Tracer(const Tracer&) = delete;
  Tracer& operator=(const Tracer&) = delete;

  const TraceOptions& Options() const { return options_; }
  int ThreadCount() const;

  // Traces `scene` through `accel`, which must have been built from it (or from a scene with the
  // same meshes and instances), seen through `view` (a rigid view matrix, the camera's
  // projection), lit by `lights` (world space) and `ambient` (D3DRS_AMBIENT).
  TraceStats Render(const Scene& scene, const Accel& accel, const View& view,
                    std::span<const Light> lights, const color4& ambient, TraceImages& out,
                    const TraceControl* control = nullptr);
  // The scene's own lights and ambient.
  TraceStats Render(const Scene& scene, const Accel& accel, const View& view, TraceImages& out,
                    const TraceControl* control = nullptr);

  struct Impl;

 private:
  TraceOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gimbal
