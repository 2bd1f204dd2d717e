// Shared helpers for the math tests: GLM conversion, seeded random inputs, double references.
#pragma once

#include <cmath>
#include <cstring>
#include <random>

#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "gimbal/math/math.hpp"

namespace gimbal::test {

// gimbal's row-vector matrix and GLM's column-vector matrix of the same transform share bytes.
inline glm::mat4 ToGlm(const matrix4& m) { return glm::make_mat4(m.Data()); }
inline matrix4 FromGlm(const glm::mat4& g) {
  matrix4 m;
  std::memcpy(m.Data(), glm::value_ptr(g), sizeof(float) * 16);
  return m;
}
inline glm::vec3 ToGlm(const point3& p) { return {p.x, p.y, p.z}; }

// Largest |a - b| relative to max(1, |b|) over all entries.
inline float MaxRelError(const matrix4& a, const matrix4& b) {
  float e = 0.0f;
  for (int i = 0; i < 16; ++i) {
    const float d = std::fabs(a.Data()[i] - b.Data()[i]) / std::fmax(1.0f, std::fabs(b.Data()[i]));
    e = std::fmax(e, d);
  }
  return e;
}

// A point or vector in double precision, for reference computations.
struct D3 {
  double x = 0, y = 0, z = 0;
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};
inline D3 operator-(D3 a, D3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline D3 operator+(D3 a, D3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline D3 operator*(D3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline double Dot(D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline double Len(D3 a) { return std::sqrt(Dot(a, a)); }
inline D3 Cross(D3 a, D3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline D3 ToD(const point3& p) { return {p.x, p.y, p.z}; }

class Rng {
 public:
  explicit Rng(uint32_t seed) : gen_(seed) {}
  float Uniform(float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(gen_); }
  point3 Point(float r = 10.0f) { return {Uniform(-r, r), Uniform(-r, r), Uniform(-r, r)}; }
  point3 UnitVector() {
    for (;;) {
      const point3 p = Point(1.0f);
      const float m2 = p.MagSquared();
      if (m2 > 1e-4f && m2 <= 1.0f) return p / std::sqrt(m2);
    }
  }
  float Angle() { return Uniform(-kPi, kPi); }
  quat Rotation() { return quat::AxisAngle(UnitVector(), Angle()); }
  // A random rigid transform: rotation then translation.
  matrix4 Rigid() { return Rotation().ToMatrix() * matrix4::Translation(Point()); }

 private:
  std::mt19937 gen_;
};

}  // namespace gimbal::test
