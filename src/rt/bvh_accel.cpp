// AccelKind::Bvh: the four-wide BVH of bvh.hpp over the scene's world-space triangles.
#include <algorithm>

#include "bvh.hpp"
#include "bvh_accel.hpp"
#include "soup.hpp"

namespace gimbal::detail {
namespace {

BvhPath PathFor(const AccelOptions& options) {
  SimdLevel level = options.simd.value_or(ActiveSimdLevel());
  while (level != SimdLevel::Scalar && !IsSupported(level)) level = SimdLevel(int(level) - 1);
  switch (level) {
    case SimdLevel::Scalar:
      return BvhPath::Scalar;
    case SimdLevel::SSE2:
      return BvhPath::Sse2;
    case SimdLevel::AVX2:
    case SimdLevel::AVX512:
      return BvhPath::Avx2;
  }
  return BvhPath::Sse2;
}

class BvhAccel final : public Accel {
 public:
  BvhAccel(WorldSoup soup, const AccelOptions& options)
      : soup_(std::move(soup)),
        bvh_(BuildBvh4(soup_.triangles, options.threads)),
        path_(PathFor(options)) {
    stats_.kind = AccelKind::Bvh;
    stats_.triangles = soup_.triangles.size();
    stats_.nodes = bvh_.nodes.size();
    stats_.leaves = bvh_.leaves;
    stats_.maxDepth = bvh_.maxDepth;
    stats_.bytes = bvh_.Bytes() + soup_.instanceFirst.size() * sizeof(uint32_t);
    soup_.triangles = {};  // the leaves keep their own copies
  }

  std::optional<hit3> Intersect(const ray3& r) const override {
    hit3 h;
    if (!BvhIntersect(bvh_, r, path_, h)) return std::nullopt;
    soup_.Identify(h.primitive, h);
    return h;
  }
  bool IntersectP(const ray3& r) const override { return BvhIntersectP(bvh_, r, path_); }

 private:
  WorldSoup soup_;
  Bvh4 bvh_;
  BvhPath path_;
};

}  // namespace

std::unique_ptr<Accel> MakeBvhAccel(const Scene& scene, const AccelOptions& options) {
  return std::make_unique<BvhAccel>(GatherWorld(scene), options);
}

}  // namespace gimbal::detail
