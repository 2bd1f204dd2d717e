// color3 / color4: float RGB(A) colours, nominally in [0, 1], with Direct3D's D3DCOLOR packing.
#pragma once

#include <cstdint>
#include <iosfwd>

#include "gimbal/math/scalar.hpp"

namespace gimbal {

struct color3 {
  float r = 0.0f, g = 0.0f, b = 0.0f;

  constexpr color3() = default;
  constexpr color3(float r_, float g_, float b_) : r(r_), g(g_), b(b_) {}

  constexpr color3& operator+=(const color3& c) {
    r += c.r;
    g += c.g;
    b += c.b;
    return *this;
  }
  constexpr color3& operator-=(const color3& c) {
    r -= c.r;
    g -= c.g;
    b -= c.b;
    return *this;
  }
  constexpr color3& operator*=(const color3& c) {
    r *= c.r;
    g *= c.g;
    b *= c.b;
    return *this;
  }
  constexpr color3& operator*=(float s) {
    r *= s;
    g *= s;
    b *= s;
    return *this;
  }

  // Each channel clamped to [0, 1] (NaN becomes 0).
  constexpr color3 Saturated() const {
    return {gimbal::Saturate(r), gimbal::Saturate(g), gimbal::Saturate(b)};
  }
  constexpr color3& Saturate() { return *this = Saturated(); }
  // A8R8G8B8 with alpha 255 (see color4::MakeDWord).
  uint32_t MakeDWord() const;
  static color3 FromDWord(uint32_t argb);

  static const color3 Black, Gray, White, Red, Green, Blue, Magenta, Cyan, Yellow;
};

struct color4 {
  float r = 0.0f, g = 0.0f, b = 0.0f, a = 1.0f;

  constexpr color4() = default;
  constexpr color4(float r_, float g_, float b_, float a_ = 1.0f) : r(r_), g(g_), b(b_), a(a_) {}
  constexpr color4(const color3& c, float a_ = 1.0f) : r(c.r), g(c.g), b(c.b), a(a_) {}

  constexpr color3 Rgb() const { return {r, g, b}; }

  constexpr color4& operator+=(const color4& c) {
    r += c.r;
    g += c.g;
    b += c.b;
    a += c.a;
    return *this;
  }
  constexpr color4& operator-=(const color4& c) {
    r -= c.r;
    g -= c.g;
    b -= c.b;
    a -= c.a;
    return *this;
  }
  constexpr color4& operator*=(const color4& c) {
    r *= c.r;
    g *= c.g;
    b *= c.b;
    a *= c.a;
    return *this;
  }
  constexpr color4& operator*=(float s) {
    r *= s;
    g *= s;
    b *= s;
    a *= s;
    return *this;
  }

  constexpr color4 Saturated() const {
    return {gimbal::Saturate(r), gimbal::Saturate(g), gimbal::Saturate(b), gimbal::Saturate(a)};
  }
  constexpr color4& Saturate() { return *this = Saturated(); }

  // Packs as D3DCOLOR: A8R8G8B8, (a << 24) | (r << 16) | (g << 8) | b. Channels are saturated
  // first and rounded to nearest (as D3DXCOLOR's DWORD conversion does). Images keep their
  // pixels in the other layout, RGBA8 bytes (Image::PackRgba8).
  uint32_t MakeDWord() const;
  // The reverse: each 8-bit channel / 255.
  static color4 FromDWord(uint32_t argb);

  static const color4 Black, Gray, White, Red, Green, Blue, Magenta, Cyan, Yellow;
};

constexpr color3 operator+(color3 a, const color3& b) { return a += b; }
constexpr color3 operator-(color3 a, const color3& b) { return a -= b; }
constexpr color3 operator*(color3 a, const color3& b) { return a *= b; }
constexpr color3 operator*(color3 a, float s) { return a *= s; }
constexpr color3 operator*(float s, color3 a) { return a *= s; }
constexpr color3 operator/(color3 a, float s) { return a *= 1.0f / s; }
constexpr bool operator==(const color3& a, const color3& b) {
  return a.r == b.r && a.g == b.g && a.b == b.b;
}
constexpr color3 Lerp(const color3& a, const color3& b, float t) { return a + (b - a) * t; }

constexpr color4 operator+(color4 a, const color4& b) { return a += b; }
constexpr color4 operator-(color4 a, const color4& b) { return a -= b; }
constexpr color4 operator*(color4 a, const color4& b) { return a *= b; }
constexpr color4 operator*(color4 a, float s) { return a *= s; }
constexpr color4 operator*(float s, color4 a) { return a *= s; }
constexpr color4 operator/(color4 a, float s) { return a *= 1.0f / s; }
constexpr bool operator==(const color4& a, const color4& b) {
  return a.r == b.r && a.g == b.g && a.b == b.b && a.a == b.a;
}
constexpr color4 Lerp(const color4& a, const color4& b, float t) { return a + (b - a) * t; }

bool ApproxEqual(const color3& a, const color3& b, float tolerance = kEpsilon);
bool ApproxEqual(const color4& a, const color4& b, float tolerance = kEpsilon);

inline constexpr color3 color3::Black{0.0f, 0.0f, 0.0f};
inline constexpr color3 color3::Gray{0.5f, 0.5f, 0.5f};
inline constexpr color3 color3::White{1.0f, 1.0f, 1.0f};
inline constexpr color3 color3::Red{1.0f, 0.0f, 0.0f};
inline constexpr color3 color3::Green{0.0f, 1.0f, 0.0f};
inline constexpr color3 color3::Blue{0.0f, 0.0f, 1.0f};
inline constexpr color3 color3::Magenta{1.0f, 0.0f, 1.0f};
inline constexpr color3 color3::Cyan{0.0f, 1.0f, 1.0f};
inline constexpr color3 color3::Yellow{1.0f, 1.0f, 0.0f};

inline constexpr color4 color4::Black{0.0f, 0.0f, 0.0f, 1.0f};
inline constexpr color4 color4::Gray{0.5f, 0.5f, 0.5f, 1.0f};
inline constexpr color4 color4::White{1.0f, 1.0f, 1.0f, 1.0f};
inline constexpr color4 color4::Red{1.0f, 0.0f, 0.0f, 1.0f};
inline constexpr color4 color4::Green{0.0f, 1.0f, 0.0f, 1.0f};
inline constexpr color4 color4::Blue{0.0f, 0.0f, 1.0f, 1.0f};
inline constexpr color4 color4::Magenta{1.0f, 0.0f, 1.0f, 1.0f};
inline constexpr color4 color4::Cyan{0.0f, 1.0f, 1.0f, 1.0f};
inline constexpr color4 color4::Yellow{1.0f, 1.0f, 0.0f, 1.0f};

std::ostream& operator<<(std::ostream& os, const color3& c);
std::ostream& operator<<(std::ostream& os, const color4& c);

}  // namespace gimbal
