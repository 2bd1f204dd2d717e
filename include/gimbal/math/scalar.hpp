// Scalar helpers shared by the math module: constants, angle conversion, tolerant compares.
#pragma once

#include <algorithm>
#include <cmath>

namespace gimbal {

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kTwoPi = 2.0f * kPi;
inline constexpr float kHalfPi = 0.5f * kPi;

// Default absolute tolerance for approximate comparisons and plane classification.
inline constexpr float kEpsilon = 1e-5f;

constexpr float DegToRad(float degrees) { return degrees * (kPi / 180.0f); }
constexpr float RadToDeg(float radians) { return radians * (180.0f / kPi); }

// |a - b| <= tolerance; false when either is NaN.
inline bool ApproxEqual(float a, float b, float tolerance = kEpsilon) {
  return std::fabs(a - b) <= tolerance;
}

// Clamps to [0, 1]; NaN becomes 0 so packed colours and depths stay defined.
constexpr float Saturate(float v) { return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; }

constexpr float Lerp(float a, float b, float t) { return a + (b - a) * t; }

}  // namespace gimbal
