// AccelKind::Bvh: the four-wide BVH of bvh.hpp. A scene whose instances are all placed by the
// identity gets one tree over its world-space triangles; any other gets two levels: each mesh
// an instance uses is built once in its own space, and a tree over the instances' world boxes
// takes a ray into each instance's mesh by its inverse.
#include <algorithm>
#include <cmath>

#include "bvh.hpp"
#include "bvh_accel.hpp"
#include "gimbal/core/thread_pool.hpp"
#include "gimbal/math/matrix4.hpp"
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

bool IsIdentity(const matrix4& m) {
  const float* a = &m._11;
  const float* b = &matrix4::Identity._11;
  for (int i = 0; i < 16; ++i)
    if (a[i] != b[i]) return false;
  return true;
}

bool AllIdentity(const Scene& scene) {
  for (const Instance& inst : scene.instances)
    if (!IsIdentity(inst.world)) return false;
  return true;
}

// A mesh's triangles in its own space, each at its index; one with an index out of range is
// (0, 0, 0) three times (never hit).
std::vector<triangle3> ObjectTriangles(const Mesh& m) {
  std::vector<triangle3> tris;
  tris.reserve(m.indices.size() / 3);
  const size_t n = m.positions.size();
  for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const uint32_t* idx = m.indices.data() + t;
    tris.push_back(idx[0] < n && idx[1] < n && idx[2] < n
                       ? triangle3(m.positions[idx[0]], m.positions[idx[1]], m.positions[idx[2]])
                       : triangle3());
  }
  return tris;
}

// What takes a ray into instance space and a normal out of it; false for a matrix with no
// inverse or with entries that are not finite (such an instance is left out).
bool MakeInstance(const matrix4& world, const Bvh4* mesh, BvhInstance& in) {
  in.mesh = mesh;
  in.identity = IsIdentity(world);
  if (in.identity) return true;
  const float* w = &world._11;
  for (int i = 0; i < 16; ++i)
    if (!std::isfinite(w[i])) return false;
  const std::optional<matrix4> inv = matrix4::InverseGeneral(world);
  if (!inv) return false;
  const float* v = &inv->_11;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 3; ++c) in.toObject[r][c] = v[4 * r + c];
  // The cofactors of the 3x3 part, in double: a normal n (a row vector) goes to n * C.
  double a[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a[r][c] = w[4 * r + c];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const int r1 = (r + 1) % 3, r2 = (r + 2) % 3, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
      in.cofactor[r][c] = float(a[r1][c1] * a[r2][c2] - a[r1][c2] * a[r2][c1]);
    }
  return true;
}

// The world box of a mesh's bounds under `world`, widened for the rounding of the ray's
// transform into the instance.
InstanceBox WorldBox(const Bvh4& mesh, const matrix4& world, uint32_t instance) {
  aabb3 box;
  for (int k = 0; k < 8; ++k) {
    const point3 p((k & 1) ? mesh.hi[0] : mesh.lo[0], (k & 2) ? mesh.hi[1] : mesh.lo[1],
                   (k & 4) ? mesh.hi[2] : mesh.lo[2]);
    box.Expand(p * world);
  }
  InstanceBox out;
  for (int a = 0; a < 3; ++a) {
    const float pad = (std::fabs(box.min[a]) + std::fabs(box.max[a])) * 0x1p-16f + 1e-30f;
    out.lo[a] = box.min[a] - pad;
    out.hi[a] = box.max[a] + pad;
  }
  out.instance = instance;
  return out;
}

class BvhAccel final : public Accel {
 public:
  BvhAccel(const Scene& scene, const AccelOptions& options) : path_(PathFor(options)) {
    stats_.kind = AccelKind::Bvh;
    ThreadPool pool(options.threads);
    if (AllIdentity(scene)) {
      soup_ = GatherWorld(scene);
      top_ = BuildBvh4(soup_.triangles, pool);
      stats_.triangles = soup_.triangles.size();
      soup_.triangles = {};  // the leaves keep their own copies
      stats_.nodes = top_.nodes.size();
      stats_.leaves = top_.leaves;
      stats_.maxDepth = top_.maxDepth;
      stats_.bytes = top_.Bytes() + soup_.instanceFirst.size() * sizeof(uint32_t);
      return;
    }
    meshes_.resize(scene.meshes.size());
    std::vector<bool> built(scene.meshes.size(), false);
    instances_.resize(scene.instances.size());
    std::vector<InstanceBox> boxes;
    size_t meshDepth = 0;
    for (size_t i = 0; i < scene.instances.size(); ++i) {
      const Instance& inst = scene.instances[i];
      if (inst.mesh < 0 || size_t(inst.mesh) >= scene.meshes.size()) continue;
      const size_t m = size_t(inst.mesh);
      stats_.triangles += scene.meshes[m].indices.size() / 3;
      if (!built[m]) {
        meshes_[m] = BuildBvh4(ObjectTriangles(scene.meshes[m]), pool);
        built[m] = true;
        stats_.nodes += meshes_[m].nodes.size();
        stats_.leaves += meshes_[m].leaves;
        stats_.bytes += meshes_[m].Bytes();
        meshDepth = std::max(meshDepth, meshes_[m].maxDepth);
      }
      if (meshes_[m].root == kEmptyChild) continue;
      if (MakeInstance(inst.world, &meshes_[m], instances_[i]))
        boxes.push_back(WorldBox(meshes_[m], inst.world, uint32_t(i)));
    }
    top_ = BuildInstanceBvh4(boxes, pool);
    stats_.nodes += top_.nodes.size();
    stats_.leaves += top_.leaves;
    stats_.maxDepth = top_.maxDepth + meshDepth;
    stats_.bytes += top_.Bytes() + instances_.size() * sizeof(BvhInstance);
  }

  std::optional<hit3> Intersect(const ray3& r) const override {
    hit3 h;
    if (!BvhIntersect(top_, Instances(), r, path_, h)) return std::nullopt;
    if (!Instances()) soup_.Identify(h.primitive, h);
    return h;
  }
  bool IntersectP(const ray3& r) const override {
    return BvhIntersectP(top_, Instances(), r, path_);
  }

 private:
  const BvhInstance* Instances() const { return meshes_.empty() ? nullptr : instances_.data(); }

  BvhPath path_;
  WorldSoup soup_;                      // one level: the ids
  Bvh4 top_;                            // the triangles, or the instances
  std::vector<Bvh4> meshes_;            // two levels: by mesh index
  std::vector<BvhInstance> instances_;  // by instance index
};

}  // namespace

std::unique_ptr<Accel> MakeBvhAccel(const Scene& scene, const AccelOptions& options) {
  return std::make_unique<BvhAccel>(scene, options);
}

}  // namespace gimbal::detail
