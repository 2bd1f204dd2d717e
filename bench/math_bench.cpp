// bench/math: gimbal's math core against GLM (SSE build) on the same data, with a plain copy of
// the same bytes as the memory-bandwidth limit for the batch transforms.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "bench_util.hpp"
#include "gimbal/math/math.hpp"

namespace {

using namespace gimbal;

constexpr size_t kMatrices = 1024;  // small enough to stay in L1/L2: compute-bound cases

glm::mat4 ToGlm(const matrix4& m) { return glm::make_mat4(m.Data()); }

struct Data {
  std::vector<matrix4> a, b, out;
  std::vector<glm::mat4> ga, gb, gout;
  std::vector<point3> points, outPoints;
  std::vector<glm::vec3> gpoints, goutPoints;
  matrix4 world;
  gimbal::normalMatrix normalMatrix;
};

Data& GetData() {
  static Data d = [] {
    Data x;
    std::mt19937 gen(42);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    auto randomMatrix = [&] {
      // Rotation, non-uniform scale and translation: well conditioned and invertible.
      const point3 axis(u(gen), u(gen), u(gen) + 2.0f);
      return matrix4::Scale({1.5f + u(gen), 1.5f + u(gen), 1.5f + u(gen)}) *
             matrix4::AxisAngle(axis, 3.0f * u(gen)) *
             matrix4::Translation({5 * u(gen), 5 * u(gen), 5 * u(gen)});
    };
    for (size_t i = 0; i < kMatrices; ++i) {
      x.a.push_back(randomMatrix());
      x.b.push_back(randomMatrix());
      x.ga.push_back(ToGlm(x.a.back()));
      x.gb.push_back(ToGlm(x.b.back()));
    }
    x.out.resize(kMatrices);
    x.gout.resize(kMatrices);
    const size_t n = bench::Smoke() ? 100000 : 10000000;
    x.points.resize(n);
    x.gpoints.resize(n);
    for (size_t i = 0; i < n; ++i) {
      x.points[i] = point3(u(gen), u(gen), u(gen)).Normalized();
      x.gpoints[i] = {x.points[i].x, x.points[i].y, x.points[i].z};
    }
    x.outPoints.assign(n, point3());
    x.goutPoints.assign(n, glm::vec3(0.0f));
    x.world = x.a[0];
    x.normalMatrix = matrix4::NormalMatrix(x.world);
    return x;
  }();
  return d;
}

// ---- validation: both sides must compute the same thing before their times mean anything --

bool Near(float a, float b, float tol) {
  return std::fabs(a - b) <= tol * std::fmax(1.0f, std::fabs(b));
}

bool Validate() {
  Data& d = GetData();
  for (size_t i = 0; i < kMatrices; ++i) {
    const matrix4 m = d.a[i] * d.b[i];
    const glm::mat4 g = d.gb[i] * d.ga[i];  // column vectors: the same transform, reversed
    const auto inv = matrix4::InverseGeneral(d.a[i]);
    const glm::mat4 ginv = glm::inverse(d.ga[i]);
    if (!inv) return false;
    for (int k = 0; k < 16; ++k) {
      if (!Near(m.Data()[k], (&g[0][0])[k], 1e-5f) ||
          !Near(inv->Data()[k], (&ginv[0][0])[k], 1e-3f)) {
        std::fprintf(stderr, "validation: matrix %zu entry %d differs\n", i, k);
        return false;
      }
    }
  }
  const matrix4 gimbalView = matrix4::CameraLookAt({1, 2, 3}, {0, 0, 10}, {0, 1, 0}) *
                             matrix4::PerspectiveFovLH(1.0f, 16.0f / 9.0f, 0.1f, 100.0f);
  const glm::mat4 glmView =
      glm::perspectiveLH_ZO(1.0f, 16.0f / 9.0f, 0.1f, 100.0f) *
      glm::lookAtLH(glm::vec3(1, 2, 3), glm::vec3(0, 0, 10), glm::vec3(0, 1, 0));
  for (int k = 0; k < 16; ++k)
    if (!Near(gimbalView.Data()[k], (&glmView[0][0])[k], 1e-5f)) return false;

  const size_t n = 4096;
  std::vector<point3> out(n), nout(n);
  TransformPoints(std::span(d.points.data(), n), std::span(out), d.world);
  TransformNormals(std::span(d.points.data(), n), std::span(nout), d.normalMatrix);
  const glm::mat4 gw = ToGlm(d.world);
  const glm::mat3 gn = glm::mat3(ToGlm(d.normalMatrix.Matrix()));
  for (size_t i = 0; i < n; ++i) {
    const glm::vec3 p = glm::vec3(gw * glm::vec4(d.gpoints[i], 1.0f));
    const glm::vec3 q = glm::normalize(gn * d.gpoints[i]);
    for (int k = 0; k < 3; ++k) {
      if (!Near(out[i][k], p[k], 1e-5f) || !Near(nout[i][k], q[k], 1e-5f)) {
        std::fprintf(stderr, "validation: point %zu differs\n", i);
        return false;
      }
    }
  }
  return true;
}

// ---- 4x4 multiply ----

void Mat4Multiply_gimbal(benchmark::State& state) {
  Data& d = GetData();
  for (auto _ : state) {
    for (size_t i = 0; i < kMatrices; ++i) MatMult(d.out[i], d.a[i], d.b[i]);
    benchmark::DoNotOptimize(d.out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kMatrices));
}

void Mat4Multiply_glm(benchmark::State& state) {
  Data& d = GetData();
  for (auto _ : state) {
    for (size_t i = 0; i < kMatrices; ++i) d.gout[i] = d.gb[i] * d.ga[i];
    benchmark::DoNotOptimize(d.gout.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kMatrices));
}

// ---- general inverse ----

void Inverse_gimbal(benchmark::State& state) {
  Data& d = GetData();
  for (auto _ : state) {
    for (size_t i = 0; i < kMatrices; ++i) d.out[i] = *matrix4::InverseGeneral(d.a[i]);
    benchmark::DoNotOptimize(d.out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kMatrices));
}

void Inverse_glm(benchmark::State& state) {
  Data& d = GetData();
  for (auto _ : state) {
    for (size_t i = 0; i < kMatrices; ++i) d.gout[i] = glm::inverse(d.ga[i]);
    benchmark::DoNotOptimize(d.gout.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kMatrices));
}

// ---- look-at plus projection ----

void LookAtProjection_gimbal(benchmark::State& state) {
  Data& d = GetData();
  for (auto _ : state) {
    for (size_t i = 0; i < kMatrices; ++i) {
      const point3 eye = d.a[i].GetLoc(), at = d.b[i].GetLoc();
      const float fov = 0.5f + 1e-4f * static_cast<float>(i);  // varies: no hoisting
      d.out[i] = matrix4::CameraLookAt(eye, at, point3::UnitY) *
                 matrix4::PerspectiveFovLH(fov, 1.7777f, 0.1f, 100.0f);
    }
    benchmark::DoNotOptimize(d.out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kMatrices));
}

void LookAtProjection_glm(benchmark::State& state) {
  Data& d = GetData();
  for (auto _ : state) {
    for (size_t i = 0; i < kMatrices; ++i) {
      const glm::vec3 eye(d.ga[i][3]), at(d.gb[i][3]);
      const float fov = 0.5f + 1e-4f * static_cast<float>(i);
      d.gout[i] = glm::perspectiveLH_ZO(fov, 1.7777f, 0.1f, 100.0f) *
                  glm::lookAtLH(eye, at, glm::vec3(0, 1, 0));
    }
    benchmark::DoNotOptimize(d.gout.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kMatrices));
}

// ---- batch transforms over 10M points (120 MB in, 120 MB out) ----

void SetBytes(benchmark::State& state, size_t n) {
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * n * 2 * sizeof(point3)));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
}

void TransformPoints_gimbal(benchmark::State& state) {
  Data& d = GetData();
  for (auto _ : state) {
    TransformPoints(std::span<const point3>(d.points), std::span(d.outPoints), d.world);
    benchmark::ClobberMemory();
  }
  SetBytes(state, d.points.size());
}

void TransformPoints_glm(benchmark::State& state) {
  Data& d = GetData();
  const glm::mat4 m = ToGlm(d.world);
  for (auto _ : state) {
    const size_t n = d.gpoints.size();
    for (size_t i = 0; i < n; ++i) d.goutPoints[i] = glm::vec3(m * glm::vec4(d.gpoints[i], 1.0f));
    benchmark::ClobberMemory();
  }
  SetBytes(state, d.points.size());
}

void TransformNormals_gimbal(benchmark::State& state) {
  Data& d = GetData();
  for (auto _ : state) {
    TransformNormals(std::span<const point3>(d.points), std::span(d.outPoints), d.normalMatrix);
    benchmark::ClobberMemory();
  }
  SetBytes(state, d.points.size());
}

void TransformNormals_glm(benchmark::State& state) {
  Data& d = GetData();
  const glm::mat3 m = glm::mat3(ToGlm(d.normalMatrix.Matrix()));
  for (auto _ : state) {
    const size_t n = d.gpoints.size();
    for (size_t i = 0; i < n; ++i) d.goutPoints[i] = glm::normalize(m * d.gpoints[i]);
    benchmark::ClobberMemory();
  }
  SetBytes(state, d.points.size());
}

void Copy_memcpy(benchmark::State& state) {
  Data& d = GetData();
  for (auto _ : state) {
    std::memcpy(d.outPoints.data(), d.points.data(), d.points.size() * sizeof(point3));
    benchmark::ClobberMemory();
  }
  SetBytes(state, d.points.size());
}

}  // namespace

BENCHMARK(Mat4Multiply_gimbal);
BENCHMARK(Mat4Multiply_glm);
BENCHMARK(Inverse_gimbal);
BENCHMARK(Inverse_glm);
BENCHMARK(LookAtProjection_gimbal);
BENCHMARK(LookAtProjection_glm);
BENCHMARK(TransformPoints_gimbal)->Unit(benchmark::kMillisecond);
BENCHMARK(TransformPoints_glm)->Unit(benchmark::kMillisecond);
BENCHMARK(TransformNormals_gimbal)->Unit(benchmark::kMillisecond);
BENCHMARK(TransformNormals_glm)->Unit(benchmark::kMillisecond);
BENCHMARK(Copy_memcpy)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  std::printf("gimbal math benchmark: SIMD path %s\n", ToString(ActiveSimdLevel()));
  return gimbal::bench::RunAndReport(
      argc, argv, Validate,
      {{"4x4 multiply: gimbal / glm", "Mat4Multiply_gimbal", "Mat4Multiply_glm", 1.0},
       {"general inverse: gimbal / glm", "Inverse_gimbal", "Inverse_glm", 1.0},
       {"look-at + projection: gimbal / glm", "LookAtProjection_gimbal", "LookAtProjection_glm",
        0.0},
       {"transform 10M points: gimbal / glm", "TransformPoints_gimbal", "TransformPoints_glm", 1.0},
       {"transform 10M points: gimbal / copy", "TransformPoints_gimbal", "Copy_memcpy", 1.2},
       {"transform 10M normals: gimbal / glm", "TransformNormals_gimbal", "TransformNormals_glm",
        1.0},
       {"transform 10M normals: gimbal / copy", "TransformNormals_gimbal", "Copy_memcpy", 1.2}});
}
