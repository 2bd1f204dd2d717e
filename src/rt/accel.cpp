// The back ends behind Accel: the brute-force loop, the polygon BSP tree, and the choice of
// the default (the BVH of bvh_accel.cpp).
#include "gimbal/rt/accel.hpp"

#include <chrono>

#include "bvh_accel.hpp"
#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/core/check.hpp"
#include "kdtree.hpp"
#include "soup.hpp"

namespace gimbal {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Every triangle for every ray: the reference the other back ends are tested against.
class BruteAccel final : public Accel {
 public:
  explicit BruteAccel(detail::WorldSoup soup) : soup_(std::move(soup)) {
    stats_.kind = AccelKind::Brute;
    stats_.triangles = soup_.triangles.size();
    stats_.bytes = soup_.triangles.size() * sizeof(triangle3);
  }

  std::optional<hit3> Intersect(const ray3& r) const override {
    const WatertightRay w(r);
    ray3 q = r;
    std::optional<hit3> best;
    uint32_t bestId = 0;
    for (size_t i = 0; i < soup_.triangles.size(); ++i) {
      // Narrowing tMax to the best t keeps equal hits: the first (lowest id) of a tie stays.
      if (const std::optional<hit3> h = gimbal::Intersect(q, w, soup_.triangles[i])) {
        if (!best || h->t < best->t) {
          best = h;
          bestId = uint32_t(i);
          q.tMax = h->t;
        }
      }
    }
    if (best) soup_.Identify(bestId, *best);
    return best;
  }

  bool IntersectP(const ray3& r) const override {
    const WatertightRay w(r);
    for (const triangle3& tri : soup_.triangles)
      if (gimbal::IntersectP(r, w, tri)) return true;
    return false;
  }

 private:
  detail::WorldSoup soup_;
};

// The polygon BSP tree over the world-space triangles; its hits are brute force's, bit for bit.
class BspAccel final : public Accel {
 public:
  explicit BspAccel(detail::WorldSoup soup)
      : soup_(std::move(soup)), tree_(BspTree::Build(soup_.triangles)) {
    const BspStats& s = tree_.Stats();
    stats_.kind = AccelKind::Bsp;
    stats_.triangles = soup_.triangles.size();
    stats_.nodes = s.nodes;
    stats_.leaves = s.emptyLeaves + s.solidLeaves;
    stats_.maxDepth = s.maxDepth;
    stats_.bytes = tree_.Nodes().size_bytes() + tree_.Polygons().size_bytes() +
                   tree_.Vertices().size_bytes() + tree_.TriangleRefs().size_bytes() +
                   tree_.Triangles().size_bytes();
    soup_.triangles = {};  // the tree keeps its own copy
    soup_.triangles.shrink_to_fit();
  }

  std::optional<hit3> Intersect(const ray3& r) const override {
    std::optional<hit3> h = tree_.Intersect(r);
    if (h) soup_.Identify(h->primitive, *h);
    return h;
  }
  bool IntersectP(const ray3& r) const override { return tree_.IntersectP(r); }

 private:
  detail::WorldSoup soup_;
  BspTree tree_;
};

}  // namespace

const char* ToString(AccelKind kind) {
  switch (kind) {
    case AccelKind::Auto:
      return "auto";
    case AccelKind::Brute:
      return "brute";
    case AccelKind::Bsp:
      return "bsp";
    case AccelKind::Bvh:
      return "bvh";
    case AccelKind::KdTree:
      return "kdtree";
  }
  return "?";
}

std::optional<AccelKind> ParseAccelKind(std::string_view name) {
  for (AccelKind k :
       {AccelKind::Auto, AccelKind::Brute, AccelKind::Bsp, AccelKind::Bvh, AccelKind::KdTree})
    if (name == ToString(k)) return k;
  return std::nullopt;
}

void Accel::Intersect(std::span<const ray3> rays, std::span<hit3> hits) const {
  GIMBAL_CHECK(hits.size() >= rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    const std::optional<hit3> h = Intersect(rays[i]);
    hits[i] = h ? *h : hit3{};
  }
}

void Accel::IntersectP(std::span<const ray3> rays, std::span<uint8_t> occluded) const {
  GIMBAL_CHECK(occluded.size() >= rays.size());
  for (size_t i = 0; i < rays.size(); ++i) occluded[i] = IntersectP(rays[i]) ? 1 : 0;
}

std::unique_ptr<Accel> BuildAccel(const Scene& scene, AccelKind kind, const AccelOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<Accel> accel;
  switch (kind) {
    case AccelKind::Brute:
      accel = std::make_unique<BruteAccel>(detail::GatherWorld(scene));
      break;
    case AccelKind::Bsp:
      accel = std::make_unique<BspAccel>(detail::GatherWorld(scene));
      break;
    case AccelKind::Auto:  // the BVH: see accel.hpp
    case AccelKind::Bvh:
      accel = detail::MakeBvhAccel(scene, options);
      break;
    case AccelKind::KdTree:
      accel = detail::MakeKdTreeAccel(detail::GatherWorld(scene), options);
      break;
  }
  GIMBAL_CHECK(accel);
  accel->stats_.buildMs = MsSince(t0);
  return accel;
}

}  // namespace gimbal
