// Colour packing and printing.
#include "gimbal/math/color.hpp"

#include <ostream>

namespace gimbal {
namespace {

uint32_t ToByte(float v) { return static_cast<uint32_t>(Saturate(v) * 255.0f + 0.5f); }
float FromByte(uint32_t v) { return static_cast<float>(v & 0xFFu) * (1.0f / 255.0f); }

}  // namespace

uint32_t color4::MakeDWord() const {
  return (ToByte(a) << 24) | (ToByte(r) << 16) | (ToByte(g) << 8) | ToByte(b);
}

color4 color4::FromDWord(uint32_t argb) {
  return {FromByte(argb >> 16), FromByte(argb >> 8), FromByte(argb), FromByte(argb >> 24)};
}

uint32_t color3::MakeDWord() const { return color4(*this, 1.0f).MakeDWord(); }
color3 color3::FromDWord(uint32_t argb) { return color4::FromDWord(argb).Rgb(); }

bool ApproxEqual(const color3& a, const color3& b, float tolerance) {
  return ApproxEqual(a.r, b.r, tolerance) && ApproxEqual(a.g, b.g, tolerance) &&
         ApproxEqual(a.b, b.b, tolerance);
}

bool ApproxEqual(const color4& a, const color4& b, float tolerance) {
  return ApproxEqual(a.Rgb(), b.Rgb(), tolerance) && ApproxEqual(a.a, b.a, tolerance);
}

std::ostream& operator<<(std::ostream& os, const color3& c) {
  return os << "(" << c.r << ", " << c.g << ", " << c.b << ")";
}

std::ostream& operator<<(std::ostream& os, const color4& c) {
  return os << "(" << c.r << ", " << c.g << ", " << c.b << ", " << c.a << ")";
}

}  // namespace gimbal
