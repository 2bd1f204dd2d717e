// Ray queries over a scene's triangles, one interface over several back ends: the closest hit
// of a ray and whether anything blocks it (a shadow ray), one ray at a time or many.
//
// Every back end answers with the math core's watertight test (triangle3.hpp) on the same
// triangles, so for a scene whose instances are placed by the identity (a mesh file, a level)
// each returns what the brute-force loop returns, bit for bit: the closest t within
// [tMin, tMax], and on a tie the lower (instance, primitive). Instances placed by other
// matrices are tested in their mesh's own space, the ray taken there by the instance's inverse
// (t is the same parameter), so their t may differ from a world-space test by rounding.
//
// Degenerate input is no error: triangles with a vertex that is not finite, or with no area,
// are never hit; a ray whose direction is zero or not finite hits nothing; a scene with no
// triangles builds an accelerator that hits nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>

#include "gimbal/core/cpu.hpp"
#include "gimbal/math/hit3.hpp"
#include "gimbal/math/ray3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

// Brute: every triangle for every ray (the reference). Bsp: the polygon BSP tree of
// bsp/bsp_tree.hpp. Bvh: a bounding volume hierarchy, built by the binned surface area heuristic
// on AccelOptions::threads and collapsed to four children a node, with SIMD node and triangle
// tests; instanced scenes get two levels, each mesh built once. Auto is the BVH: on 1920x1080
// primary rays from a framing camera, one thread, it traces the bunny about 5 times as fast as
// the BSP tree (10 against 1.9 M rays/s) and ctf_inyard about 28 times (3.1 against 0.11), and
// builds in 60 ms against 970 (bunny) and 40 against 250 (ctf_inyard).
// KdTree: the SAH kd-tree (an axis-aligned BSP) of src/rt/kdtree.hpp.
enum class AccelKind { Auto, Brute, Bsp, Bvh, KdTree };

const char* ToString(AccelKind kind);  // "auto", "brute", "bsp", "bvh"
std::optional<AccelKind> ParseAccelKind(std::string_view name);

struct AccelOptions {
  int threads = 0;  // for the build; 0: AvailableCores()
  // The traversal's instruction set; unset: ActiveSimdLevel(). Back ends without SIMD paths
  // ignore it.
  std::optional<SimdLevel> simd;
};

struct AccelStats {
  AccelKind kind = AccelKind::Brute;
  size_t triangles = 0;  // over instances
  size_t nodes = 0;      // of every level of the structure (0 for brute force)
  size_t leaves = 0;
  size_t maxDepth = 0;
  size_t bytes = 0;  // memory the structure holds
  double buildMs = 0.0;
};

class Accel;
std::unique_ptr<Accel> BuildAccel(const Scene& scene, AccelKind kind, const AccelOptions& options);

class Accel {
 public:
  virtual ~Accel() = default;
  Accel(const Accel&) = delete;
  Accel& operator=(const Accel&) = delete;

  // The closest hit within [r.tMin, r.tMax]: t, u, v of the triangle hit, `primitive` its index
  // in its mesh (the mesh's triangle i is indices 3i, 3i + 1, 3i + 2), `instance` the index of
  // its instance in the scene, `normal` the triangle's (b - a) ^ (c - a) in world space (for an
  // instance, its mesh's normal by the instance's normal matrix), not normalised. Empty when
  // nothing is hit.
  virtual std::optional<hit3> Intersect(const ray3& r) const = 0;
  // Whether anything is hit within [r.tMin, r.tMax], stopping at the first hit found.
  virtual bool IntersectP(const ray3& r) const = 0;
  // Many rays: hits[i] for rays[i], t = infinity and ids kNoId for a miss; occluded[i] 1 or 0.
  // Back ends with ray packets or streams override these; the answers are those of the
  // one-ray queries.
  virtual void Intersect(std::span<const ray3> rays, std::span<hit3> hits) const;
  virtual void IntersectP(std::span<const ray3> rays, std::span<uint8_t> occluded) const;

  const AccelStats& Stats() const { return stats_; }

 protected:
  Accel() = default;
  AccelStats stats_;

 private:
  friend std::unique_ptr<Accel> BuildAccel(const Scene&, AccelKind, const AccelOptions&);
};

// Builds `kind` over every instance of `scene` (Auto: the back end that measures fastest, see
// accel.cpp). The accelerator keeps its own copy of what it needs: `scene` may change or go
// after the call.
std::unique_ptr<Accel> BuildAccel(const Scene& scene, AccelKind kind = AccelKind::Auto,
                                  const AccelOptions& options = {});

}  // namespace gimbal
