// Every InverseGeneral path (SSE2, AVX2+FMA) against the scalar reference, including the cases
// where the fast paths hand over to it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "gimbal/core/cpu.hpp"
#include "math/matrix4_kernels.hpp"
#include "math/test_util.hpp"

namespace gimbal {
namespace {

using Path = std::optional<matrix4> (*)(const matrix4&, float);

struct PathCase {
  const char* name;
  Path path;
  SimdLevel needs;
};

const PathCase kPaths[] = {
    {"sse2", detail::InverseGeneralSse2, SimdLevel::Scalar},
    {"avx2", detail::InverseGeneralAvx2, SimdLevel::AVX2},
};

std::vector<matrix4> Inputs() {
  test::Rng rng(7);
  std::vector<matrix4> out;
  for (int i = 0; i < 500; ++i) {
    matrix4 m;
    for (int k = 0; k < 16; ++k) m.Data()[k] = rng.Uniform(-2.0f, 2.0f);
    out.push_back(m);
    out.push_back(matrix4::Scale(
                      {rng.Uniform(0.1f, 5.0f), rng.Uniform(0.1f, 5.0f), rng.Uniform(0.1f, 5.0f)}) *
                  rng.Rigid());
  }
  out.push_back(matrix4::PerspectiveFovLH(1.0f, 1.5f, 0.01f, 1e4f));
  out.push_back(matrix4::Viewport(1920.0f, 1080.0f));
  out.push_back(matrix4::Scale(1e-15f));  // determinant underflows: reference path
  out.push_back(matrix4::Scale(1e15f));   // overflows: reference path
  matrix4 singular = out[0];
  singular.SetRow(1, singular.Row(0));
  out.push_back(singular);
  matrix4 withNan = out[1];
  withNan._23 = std::numeric_limits<float>::quiet_NaN();
  out.push_back(withNan);
  matrix4 withInf = out[1];
  withInf._41 = std::numeric_limits<float>::infinity();
  out.push_back(withInf);
  out.push_back(matrix4(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0));
  return out;
}

TEST(InverseGeneralPaths, AgreeWithScalarReference) {
  const std::vector<matrix4> inputs = Inputs();
  for (const PathCase& p : kPaths) {
    if (!IsSupported(p.needs)) {
      std::printf("skipping %s: not supported by this CPU\n", p.name);
      continue;
    }
    for (size_t i = 0; i < inputs.size(); ++i) {
      const auto want = detail::InverseGeneralScalar(inputs[i], matrix4::kSingularTolerance);
      const auto got = p.path(inputs[i], matrix4::kSingularTolerance);
      ASSERT_EQ(want.has_value(), got.has_value()) << p.name << " input " << i;
      if (!want) continue;
      // Different operation orders (and FMA) round differently; the difference grows with the
      // condition number, estimated here as max|M| * max|inverse| * 4.
      float scale = 0.0f, size = 0.0f;
      for (int k = 0; k < 16; ++k) {
        scale = std::fmax(scale, std::fabs(want->Data()[k]));
        size = std::fmax(size, std::fabs(inputs[i].Data()[k]));
      }
      const float cond = std::fmax(1.0f, 4.0f * size * scale);
      for (int k = 0; k < 16; ++k)
        ASSERT_NEAR(got->Data()[k], want->Data()[k], 1e-6f * cond * scale)
            << p.name << " input " << i << " entry " << k;
      ASSERT_TRUE(IsFinite(*got));
    }
  }
}

TEST(InverseGeneralPaths, DispatchedEntryMatchesAPath) {
  const matrix4 m = matrix4::YRot(0.3f) * matrix4::Scale({2.0f, 3.0f, 4.0f}) *
                    matrix4::Translation({1.0f, -2.0f, 5.0f});
  const auto inv = matrix4::InverseGeneral(m);
  ASSERT_TRUE(inv.has_value());
  EXPECT_TRUE(ApproxEqual(m * *inv, matrix4::Identity, 1e-5f));
}

}  // namespace
}  // namespace gimbal
