// Batch transforms: every SIMD path against the scalar reference and the per-element operators,
// over all tail lengths, misaligned and in-place buffers, the streaming-store sizes, zero
// normals and NaN inputs.
#include "gimbal/math/batch.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <type_traits>
#include <vector>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::Rng;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

template <typename T>
constexpr size_t kComponents = sizeof(T) / sizeof(float);

template <typename T>
T Sentinel();
template <>
point3 Sentinel<point3>() {
  return {-12345.5f, 6789.25f, 42.125f};
}
template <>
point4 Sentinel<point4>() {
  return {-12345.5f, 6789.25f, 42.125f, -0.5f};
}

// n elements placed `byteOffset` bytes past a 64-byte boundary (the guards before them keep
// that offset modulo 32), between guard elements that must stay untouched.
template <typename T>
class Buffer {
 public:
  static constexpr size_t kGuard = 8;
  Buffer(size_t n, size_t byteOffset) : n_(n) {
    static_assert(kGuard * sizeof(T) % 32 == 0);
    raw_ = static_cast<std::byte*>(
        ::operator new ((n + 2 * kGuard) * sizeof(T) + byteOffset, std::align_val_t{64}));
    first_ = reinterpret_cast<T*>(raw_ + byteOffset);
    for (size_t i = 0; i < n + 2 * kGuard; ++i) new (first_ + i) T(Sentinel<T>());
  }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer() { ::operator delete (raw_, std::align_val_t{64}); }

  std::span<T> Span() { return {first_ + kGuard, n_}; }
  std::span<const T> Span() const { return {first_ + kGuard, n_}; }
  ::testing::AssertionResult GuardsIntact() const {
    const T s = Sentinel<T>();
    for (size_t i = 0; i < n_ + 2 * kGuard; ++i) {
      if (i == kGuard) i += n_;
      if (std::memcmp(first_ + i, &s, sizeof(T)) != 0)
        return ::testing::AssertionFailure() << "guard element " << i << " overwritten";
    }
    return ::testing::AssertionSuccess();
  }

 private:
  size_t n_;
  std::byte* raw_;
  T* first_;
};

// The per-element operators the batch functions are specified by.
point3 Reference(const point3& p, const matrix4& m, point3*) { return p * m; }
point4 Reference(const point3& p, const matrix4& m, point4*) { return point4(p, 1.0f) * m; }

enum class Op { Points, PointsH, Normals };

// Per-component error bound for a fused (AVX2) path: 1e-6 of the magnitude of the terms.
double Bound(Op op, const point3& p, const matrix4& m, size_t j) {
  const int col = static_cast<int>(j);
  double mag = std::fabs(p.x * double(m(0, col))) + std::fabs(p.y * double(m(1, col))) +
               std::fabs(p.z * double(m(2, col)));
  if (op != Op::Normals) return 1e-6 * (mag + std::fabs(m(3, col)));
  // Normals: relative to the transformed length, plus the normalization's own rounding.
  double v[3], len2 = 0.0, sum = 0.0, mags[3];
  for (int k = 0; k < 3; ++k) {
    v[k] = p.x * double(m(0, k)) + p.y * double(m(1, k)) + p.z * double(m(2, k));
    mags[k] = std::fabs(p.x * double(m(0, k))) + std::fabs(p.y * double(m(1, k))) +
              std::fabs(p.z * double(m(2, k)));
    len2 += v[k] * v[k];
  }
  if (len2 == 0.0) return 0.0;
  const double len = std::sqrt(len2);
  for (double mk : mags) sum += (mk / len) * (mk / len);
  return 1e-6 * (mag / len + sum);
}

// Exact (bitwise, NaN where the reference has NaN) for Scalar and SSE2; within Bound for AVX2.
template <typename T>
::testing::AssertionResult Agrees(SimdLevel level, Op op, std::span<const point3> in,
                                  std::span<const T> got, std::span<const T> ref,
                                  const matrix4& m) {
  if (got.size() != ref.size()) return ::testing::AssertionFailure() << "size mismatch";
  const bool exact = level < SimdLevel::AVX2;  // fused multiply-adds and rsqrt from AVX2 up
  for (size_t i = 0; i < got.size(); ++i) {
    for (size_t j = 0; j < kComponents<T>; ++j) {
      const float g = got[i][static_cast<int>(j)], r = ref[i][static_cast<int>(j)];
      bool ok;
      if (std::isnan(r) || std::isnan(g)) {
        ok = std::isnan(r) && std::isnan(g);
      } else if (exact) {
        ok = std::memcmp(&g, &r, sizeof g) == 0;
      } else {
        ok = std::fabs(double(g) - r) <= Bound(op, in[i], m, j);
      }
      if (!ok)
        return ::testing::AssertionFailure()
               << ToString(level) << ": element " << i << " of " << got.size() << " component " << j
               << ": " << g << " vs " << r << " (diff " << double(g) - r << ") for input " << in[i];
    }
  }
  return ::testing::AssertionSuccess();
}

void Apply(SimdLevel level, Op op, std::span<const point3> in, std::span<point3> out,
           const matrix4& m) {
  if (op == Op::Normals)
    TransformNormals(level, in, out, normalMatrix::AsIs(m));
  else
    TransformPoints(level, in, out, m);
}
void Apply(SimdLevel level, Op, std::span<const point3> in, std::span<point4> out,
           const matrix4& m) {
  TransformPoints(level, in, out, m);
}

template <typename T>
std::vector<T> PerElement(Op op, std::span<const point3> in, const matrix4& m) {
  std::vector<T> out;
  out.reserve(in.size());
  for (const point3& p : in) {
    if constexpr (std::is_same_v<T, point3>) {
      out.push_back(op == Op::Normals ? TransformNormal(p, normalMatrix::AsIs(m))
                                      : Reference(p, m, static_cast<T*>(nullptr)));
    } else {
      out.push_back(Reference(p, m, static_cast<T*>(nullptr)));
    }
  }
  return out;
}

// Transforms `in` on `level` into a buffer at `outOffset` bytes and checks guards, the
// per-element operators and the scalar path.
template <typename T>
void Check(SimdLevel level, Op op, std::span<const point3> in, size_t outOffset, const matrix4& m) {
  Buffer<T> out(in.size(), outOffset);
  Apply(level, op, in, out.Span(), m);
  EXPECT_TRUE(out.GuardsIntact()) << ToString(level) << " n " << in.size() << " offset "
                                  << outOffset;
  const std::vector<T> ref = PerElement<T>(op, in, m);
  EXPECT_TRUE(Agrees<T>(level, op, in, out.Span(), ref, m)) << "offset " << outOffset;
  std::vector<T> scalar(in.size());
  Apply(SimdLevel::Scalar, op, in, std::span<T>(scalar), m);
  EXPECT_TRUE(Agrees<T>(level, op, in, out.Span(), scalar, m)) << "vs scalar path";
}

matrix4 RandomMatrix(Rng& rng) {
  matrix4 m;
  for (int i = 0; i < 16; ++i) m.Data()[i] = rng.Uniform(-3.0f, 3.0f);
  return m;
}

matrix4 RandomWorld(Rng& rng) {
  const point3 s(rng.Uniform(0.2f, 4.0f), rng.Uniform(0.2f, 4.0f), rng.Uniform(-4.0f, -0.2f));
  return matrix4::Scale(s) * rng.Rigid();
}

std::vector<point3> RandomPoints(Rng& rng, size_t n, float r) {
  std::vector<point3> v(n);
  for (point3& p : v) p = rng.Point(r);
  return v;
}

class Batch : public ::testing::TestWithParam<SimdLevel> {
 protected:
  void SetUp() override {
    if (!IsSupported(GetParam()))
      GTEST_SKIP() << ToString(GetParam()) << " is not supported on this CPU";
  }
  SimdLevel level() const { return GetParam(); }
};

TEST_P(Batch, EveryTailLengthAndOutputAlignment) {
  Rng rng(1);
  const matrix4 m = RandomMatrix(rng);
  const matrix4 nm = matrix4::NormalMatrix(RandomWorld(rng)).Matrix();
  for (size_t n = 0; n <= 40; ++n) {
    // The input is misaligned too (by 0..2 floats).
    Buffer<point3> in(n, 4 * (n % 3));
    for (point3& p : in.Span()) p = rng.Point(100.0f);
    for (size_t k = 0; k < 8; ++k) {
      SCOPED_TRACE(::testing::Message() << "n " << n << " output offset " << 4 * k << " bytes");
      Check<point3>(level(), Op::Points, in.Span(), 4 * k, m);
      Check<point4>(level(), Op::PointsH, in.Span(), 4 * k, m);
      Check<point3>(level(), Op::Normals, in.Span(), 4 * k, nm);
      // Offsets by whole elements inside a larger array.
      Check<point3>(level(), Op::Points, in.Span(), 12 * k, m);
      Check<point4>(level(), Op::PointsH, in.Span(), 16 * k, m);
    }
    EXPECT_TRUE(in.GuardsIntact());
  }
}

TEST_P(Batch, InPlace) {
  Rng rng(2);
  const matrix4 m = RandomMatrix(rng);
  const matrix4 nm = matrix4::NormalMatrix(RandomWorld(rng)).Matrix();
  for (size_t n = 0; n <= 40; ++n) {
    SCOPED_TRACE(::testing::Message() << "n " << n);
    const std::vector<point3> in = RandomPoints(rng, n, 50.0f);
    for (Op op : {Op::Points, Op::Normals}) {
      const matrix4& mat = op == Op::Normals ? nm : m;
      Buffer<point3> buf(n, 4 * (n % 8));
      std::copy(in.begin(), in.end(), buf.Span().begin());
      Apply(level(), op, buf.Span(), buf.Span(), mat);
      EXPECT_TRUE(buf.GuardsIntact());
      EXPECT_TRUE(
          Agrees<point3>(level(), op, in, buf.Span(), PerElement<point3>(op, in, mat), mat));
    }
  }
}

TEST_P(Batch, StreamingStoreSizes) {
  Rng rng(3);
  const matrix4 m = RandomMatrix(rng);
  const matrix4 nm = matrix4::NormalMatrix(RandomWorld(rng)).Matrix();
  // Just above the threshold, with a tail after the vector blocks.
  const size_t n3 = kStreamingStoreBytes / sizeof(point3) + 5;
  const size_t n4 = kStreamingStoreBytes / sizeof(point4) + 3;
  ASSERT_GE(n3 * sizeof(point3), kStreamingStoreBytes);
  ASSERT_GE(n4 * sizeof(point4), kStreamingStoreBytes);
  const std::vector<point3> in = RandomPoints(rng, n3, 100.0f);
  const std::span<const point3> in4(in.data(), n4);
  // Outputs start off 16- and 32-byte alignment, so the aligned streaming loop needs a prologue.
  Check<point3>(level(), Op::Points, in, 4, m);
  Check<point3>(level(), Op::Normals, in, 8, nm);
  Check<point4>(level(), Op::PointsH, in4, 16, m);
  Check<point4>(level(), Op::PointsH, in4, 4, m);
  // In place at the streaming size.
  Buffer<point3> buf(n3, 20);
  std::copy(in.begin(), in.end(), buf.Span().begin());
  Apply(level(), Op::Points, buf.Span(), buf.Span(), m);
  EXPECT_TRUE(buf.GuardsIntact());
  EXPECT_TRUE(Agrees<point3>(level(), Op::Points, in, buf.Span(),
                             PerElement<point3>(Op::Points, in, m), m));
}

TEST_P(Batch, ZeroLengthNormalsStayZero) {
  Rng rng(4);
  const matrix4 nm = matrix4::NormalMatrix(RandomWorld(rng)).Matrix();
  std::vector<point3> in = RandomPoints(rng, 37, 1.0f);
  for (size_t i : {0u, 3u, 4u, 5u, 8u, 15u, 16u, 17u, 31u, 32u, 36u}) in[i] = point3::Zero;
  std::vector<point3> out(in.size());
  TransformNormals(level(), in, std::span<point3>(out), normalMatrix::AsIs(nm));
  for (size_t i = 0; i < in.size(); ++i) {
    if (in[i] == point3::Zero) {
      EXPECT_EQ(out[i], point3::Zero) << "element " << i;
    } else {
      EXPECT_NEAR(out[i].Mag(), 1.0f, 1e-6f) << "element " << i;
    }
  }
  EXPECT_TRUE(
      Agrees<point3>(level(), Op::Normals, in, out, PerElement<point3>(Op::Normals, in, nm), nm));

  // A singular normal matrix that flattens x and y: nonzero inputs in the xy plane map to zero.
  const matrix4 flat = matrix4::Scale(point3(0, 0, 1));
  std::vector<point3> planar(29);
  for (size_t i = 0; i < planar.size(); ++i)
    planar[i] = i % 3 ? point3(rng.Uniform(-1, 1), rng.Uniform(-1, 1), 0) : rng.UnitVector();
  std::vector<point3> out2(planar.size());
  TransformNormals(level(), planar, std::span<point3>(out2), normalMatrix::AsIs(flat));
  for (size_t i = 0; i < planar.size(); ++i) {
    ASSERT_TRUE(IsFinite(out2[i])) << "element " << i;
    if (i % 3) {
      EXPECT_EQ(out2[i], point3::Zero) << "element " << i;
    }
  }
  EXPECT_TRUE(Agrees<point3>(level(), Op::Normals, planar, out2,
                             PerElement<point3>(Op::Normals, planar, flat), flat));
}

TEST_P(Batch, TinyAndHugeNormalsAgreeWithScalar) {
  // Squared lengths in the subnormal range (1e-40) or beyond FLT_MAX (1e40): the scalar
  // reference stays finite there, so every path must too.
  Rng rng(7);
  const matrix4 nm = matrix4::NormalMatrix(rng.Rigid()).Matrix();
  for (float scale : {1e-18f, 1e-20f, 1e-21f, 1e-25f, 1e18f, 1e20f}) {
    std::vector<point3> in(19);
    for (point3& p : in) p = rng.UnitVector() * scale;
    std::vector<point3> out(in.size());
    TransformNormals(level(), in, std::span<point3>(out), normalMatrix::AsIs(nm));
    const std::vector<point3> ref = PerElement<point3>(Op::Normals, in, nm);
    // Loose: subnormal squared lengths carry only a few significant bits. One report per scale.
    for (size_t i = 0; i < in.size(); ++i) {
      if (IsFinite(out[i]) == IsFinite(ref[i]) && ApproxEqual(out[i], ref[i], 2e-3f)) continue;
      ADD_FAILURE() << ToString(level()) << " scale " << scale << " element " << i << " (of "
                    << in.size() << "): " << out[i] << " vs scalar " << ref[i] << " for input "
                    << in[i];
      break;
    }
    if (level() < SimdLevel::AVX2) {
      EXPECT_TRUE(Agrees<point3>(level(), Op::Normals, in, out, ref, nm));
    }
  }
}

TEST_P(Batch, NaNInputsStayNaNInTheSamePlaces) {
  Rng rng(5);
  const matrix4 m = RandomMatrix(rng);
  const matrix4 nm = matrix4::NormalMatrix(RandomWorld(rng)).Matrix();
  for (size_t n : {1u, 7u, 8u, 13u, 37u}) {
    std::vector<point3> in = RandomPoints(rng, n, 10.0f);
    // NaN in one component of some elements, in the vector blocks and in the tail.
    for (size_t i = 0; i < n; i += 3) in[i][static_cast<int>(i % 3)] = kNaN;
    for (size_t k = 0; k < 3; ++k) {
      SCOPED_TRACE(::testing::Message() << "n " << n << " offset " << 4 * k);
      Check<point3>(level(), Op::Points, in, 4 * k, m);
      Check<point4>(level(), Op::PointsH, in, 4 * k, m);
      Check<point3>(level(), Op::Normals, in, 4 * k, nm);
    }
    // Every component of a NaN input is NaN; the others are finite.
    std::vector<point3> out(n);
    TransformPoints(level(), in, std::span<point3>(out), m);
    for (size_t i = 0; i < n; ++i) {
      const bool nanIn = !IsFinite(in[i]);
      EXPECT_EQ(std::isnan(out[i].x) && std::isnan(out[i].y) && std::isnan(out[i].z), nanIn);
      if (!nanIn) {
        EXPECT_TRUE(IsFinite(out[i]));
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Levels, Batch,
                         ::testing::Values(SimdLevel::Scalar, SimdLevel::SSE2, SimdLevel::AVX2,
                                           SimdLevel::AVX512),
                         [](const ::testing::TestParamInfo<SimdLevel>& param) {
                           return std::string(ToString(param.param));
                         });

TEST(BatchDispatch, DefaultOverloadsUseTheActiveLevel) {
  Rng rng(6);
  const matrix4 m = RandomMatrix(rng);
  const std::vector<point3> in = RandomPoints(rng, 45, 10.0f);
  std::vector<point3> a(in.size()), b(in.size());
  std::vector<point4> c(in.size()), d(in.size());
  TransformPoints(in, std::span<point3>(a), m);
  TransformPoints(ActiveSimdLevel(), in, std::span<point3>(b), m);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(point3)), 0);
  TransformPoints(in, std::span<point4>(c), m);
  TransformPoints(ActiveSimdLevel(), in, std::span<point4>(d), m);
  EXPECT_EQ(std::memcmp(c.data(), d.data(), c.size() * sizeof(point4)), 0);
  TransformNormals(in, std::span<point3>(a), normalMatrix::AsIs(m));
  TransformNormals(ActiveSimdLevel(), in, std::span<point3>(b), normalMatrix::AsIs(m));
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(point3)), 0);
}

TEST(BatchDeathTest, MismatchedLengthsAreRejected) {
  const std::vector<point3> in(3);
  std::vector<point3> out(2);
  EXPECT_DEATH(TransformPoints(in, std::span<point3>(out), matrix4::Identity), "size");
}

}  // namespace
}  // namespace gimbal
