// color3 / color4: arithmetic, saturation, D3DCOLOR (A8R8G8B8) packing and the named colours.
#include "gimbal/math/color.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// D3DCOLOR_ARGB.
constexpr uint32_t Argb(uint32_t a, uint32_t r, uint32_t g, uint32_t b) {
  return (a << 24) | (r << 16) | (g << 8) | b;
}

// Round to nearest as D3DX does, computed in double: floor(saturate(v) * 255 + 0.5).
uint32_t ReferenceByte(double v) {
  if (!(v > 0.0)) return 0;
  if (v >= 1.0) return 255;
  return static_cast<uint32_t>(std::floor(v * 255.0 + 0.5));
}

TEST(Color, Arithmetic3) {
  const color3 a(0.25f, 0.5f, 0.75f), b(0.5f, 0.25f, 0.125f);
  EXPECT_EQ(a + b, color3(0.75f, 0.75f, 0.875f));
  EXPECT_EQ(a - b, color3(-0.25f, 0.25f, 0.625f));
  EXPECT_EQ(a * b, color3(0.125f, 0.125f, 0.09375f));
  EXPECT_EQ(a * 2.0f, color3(0.5f, 1.0f, 1.5f));
  EXPECT_EQ(2.0f * a, color3(0.5f, 1.0f, 1.5f));
  EXPECT_EQ(a / 4.0f, color3(0.0625f, 0.125f, 0.1875f));
  EXPECT_EQ(Lerp(a, b, 0.5f), color3(0.375f, 0.375f, 0.4375f));
  EXPECT_EQ(Lerp(a, b, 0.0f), a);
  EXPECT_EQ(Lerp(a, b, 1.0f), b);
  color3 c = a;
  c += b;
  EXPECT_EQ(c, a + b);
  c -= b;
  EXPECT_EQ(c, a);
  c *= b;
  EXPECT_EQ(c, a * b);
  c *= 4.0f;
  EXPECT_EQ(c, a * b * 4.0f);
  EXPECT_FALSE(a == b);
  EXPECT_TRUE(ApproxEqual(a, color3(0.25f + 1e-6f, 0.5f, 0.75f - 1e-6f)));
  EXPECT_FALSE(ApproxEqual(a, color3(0.25f, 0.5f + 1e-3f, 0.75f)));
  EXPECT_TRUE(ApproxEqual(a, color3(0.25f, 0.5f + 1e-3f, 0.75f), 2e-3f));
  EXPECT_FALSE(ApproxEqual(a, color3(kNaN, 0.5f, 0.75f), 1.0f));
}

TEST(Color, Arithmetic4) {
  const color4 a(0.25f, 0.5f, 0.75f, 1.0f), b(0.5f, 0.25f, 0.125f, 0.5f);
  EXPECT_EQ(a + b, color4(0.75f, 0.75f, 0.875f, 1.5f));
  EXPECT_EQ(a - b, color4(-0.25f, 0.25f, 0.625f, 0.5f));
  EXPECT_EQ(a * b, color4(0.125f, 0.125f, 0.09375f, 0.5f));
  EXPECT_EQ(a * 2.0f, color4(0.5f, 1.0f, 1.5f, 2.0f));
  EXPECT_EQ(2.0f * a, a * 2.0f);
  EXPECT_EQ(a / 2.0f, color4(0.125f, 0.25f, 0.375f, 0.5f));
  EXPECT_EQ(Lerp(a, b, 0.5f), color4(0.375f, 0.375f, 0.4375f, 0.75f));
  color4 c = a;
  c += b;
  c -= a;
  EXPECT_EQ(c, b);
  c *= a;
  EXPECT_EQ(c, b * a);
  // Defaults and conversions.
  EXPECT_EQ(color4(), color4(0, 0, 0, 1));
  EXPECT_EQ(color3(), color3(0, 0, 0));
  EXPECT_EQ(color4(0.1f, 0.2f, 0.3f), color4(0.1f, 0.2f, 0.3f, 1.0f));
  EXPECT_EQ(color4(color3(0.1f, 0.2f, 0.3f), 0.4f), color4(0.1f, 0.2f, 0.3f, 0.4f));
  EXPECT_EQ(color4(0.1f, 0.2f, 0.3f, 0.4f).Rgb(), color3(0.1f, 0.2f, 0.3f));
  EXPECT_FALSE(a == color4(0.25f, 0.5f, 0.75f, 0.5f));  // alpha takes part
  EXPECT_FALSE(ApproxEqual(a, color4(0.25f, 0.5f, 0.75f, 0.9f)));
  EXPECT_TRUE(ApproxEqual(a, color4(0.25f, 0.5f, 0.75f, 1.0f - 1e-6f)));
}

TEST(Color, Saturated) {
  EXPECT_EQ(color3(-0.5f, 0.5f, 1.5f).Saturated(), color3(0, 0.5f, 1));
  EXPECT_EQ(color4(-0.5f, 0.5f, 1.5f, 2.0f).Saturated(), color4(0, 0.5f, 1, 1));
  EXPECT_EQ(color4(0.1f, 0.2f, 0.3f, -1.0f).Saturated(), color4(0.1f, 0.2f, 0.3f, 0.0f));
  // NaN becomes 0, infinities clamp.
  EXPECT_EQ(color3(kNaN, kInf, -kInf).Saturated(), color3(0, 1, 0));
  EXPECT_EQ(color4(kNaN, kNaN, kNaN, kNaN).Saturated(), color4(0, 0, 0, 0));
  // In place.
  color4 c(2, -2, 0.25f, kNaN);
  c.Saturate();
  EXPECT_EQ(c, color4(1, 0, 0.25f, 0));
  color3 d(kNaN, 3, 0.75f);
  EXPECT_EQ(d.Saturate(), color3(0, 1, 0.75f));
  EXPECT_EQ(d, color3(0, 1, 0.75f));
}

TEST(Color, MakeDWordIsD3DColor) {
  EXPECT_EQ(color4(1, 0, 0, 1).MakeDWord(), 0xFFFF0000u);
  EXPECT_EQ(color4(0, 1, 0, 1).MakeDWord(), 0xFF00FF00u);
  EXPECT_EQ(color4(0, 0, 1, 1).MakeDWord(), 0xFF0000FFu);
  EXPECT_EQ(color4(0, 0, 0, 1).MakeDWord(), 0xFF000000u);
  EXPECT_EQ(color4(0, 0, 0, 0).MakeDWord(), 0x00000000u);
  EXPECT_EQ(color4(1, 1, 1, 0).MakeDWord(), 0x00FFFFFFu);
  EXPECT_EQ(color4(0.5f, 0.5f, 0.5f, 0.5f).MakeDWord(), 0x80808080u);  // 127.5 rounds up
  // Each channel in its own byte.
  EXPECT_EQ(color4(0x12 / 255.0f, 0x34 / 255.0f, 0x56 / 255.0f, 0x78 / 255.0f).MakeDWord(),
            0x78123456u);
  // Saturated first; NaN packs as 0.
  EXPECT_EQ(color4(2, -1, 0.5f, 7).MakeDWord(), 0xFFFF0080u);
  EXPECT_EQ(color4(kNaN, kNaN, kNaN, kNaN).MakeDWord(), 0u);
  EXPECT_EQ(color4(kInf, -kInf, kNaN, kInf).MakeDWord(), 0xFFFF0000u);
  // color3 packs with alpha 255.
  EXPECT_EQ(color3(1, 0, 0).MakeDWord(), 0xFFFF0000u);
  EXPECT_EQ(color3(0.5f, 0.25f, 0).MakeDWord(), Argb(255, 128, 64, 0));  // 63.75 -> 64
  EXPECT_EQ(color3(0, 0, 0).MakeDWord(), 0xFF000000u);
}

TEST(Color, MakeDWordRoundsToNearest) {
  // A fine sweep of every channel against the double reference, away from exact halves.
  for (int i = -100; i <= 10100; ++i) {
    const float v = static_cast<float>(i) / 10000.0f;
    const double scaled = static_cast<double>(v) * 255.0;
    if (std::fabs(scaled - std::floor(scaled) - 0.5) < 1e-4) continue;
    const uint32_t e = ReferenceByte(v);
    ASSERT_EQ(color4(v, 0, 0, 0).MakeDWord(), Argb(0, e, 0, 0)) << "v " << v;
    ASSERT_EQ(color4(0, v, 0, 0).MakeDWord(), Argb(0, 0, e, 0)) << "v " << v;
    ASSERT_EQ(color4(0, 0, v, 0).MakeDWord(), Argb(0, 0, 0, e)) << "v " << v;
    ASSERT_EQ(color4(0, 0, 0, v).MakeDWord(), Argb(e, 0, 0, 0)) << "v " << v;
  }
  // Just below and above each rounding boundary (k + 0.5) / 255.
  for (uint32_t k = 0; k < 255; ++k) {
    const double mid = (k + 0.5) / 255.0;
    EXPECT_EQ(color3(static_cast<float>(mid - 1e-5), 0, 0).MakeDWord(), Argb(255, k, 0, 0));
    EXPECT_EQ(color3(static_cast<float>(mid + 1e-5), 0, 0).MakeDWord(), Argb(255, k + 1, 0, 0));
  }
}

TEST(Color, FromDWordRoundTrip) {
  for (uint32_t v = 0; v < 256; ++v) {
    const float expected = static_cast<float>(v) / 255.0f;
    const color4 r = color4::FromDWord(Argb(0, v, 0, 0));
    const color4 g = color4::FromDWord(Argb(0, 0, v, 0));
    const color4 b = color4::FromDWord(Argb(0, 0, 0, v));
    const color4 a = color4::FromDWord(Argb(v, 0, 0, 0));
    // Within an ulp or so of v / 255; the other channels exactly 0.
    EXPECT_NEAR(r.r, expected, 1e-7f);
    EXPECT_NEAR(g.g, expected, 1e-7f);
    EXPECT_NEAR(b.b, expected, 1e-7f);
    EXPECT_NEAR(a.a, expected, 1e-7f);
    EXPECT_EQ(r, color4(r.r, 0, 0, 0));
    EXPECT_EQ(g, color4(0, g.g, 0, 0));
    EXPECT_EQ(b, color4(0, 0, b.b, 0));
    EXPECT_EQ(a, color4(0, 0, 0, a.a));
    // Back to the same bytes.
    EXPECT_EQ(r.MakeDWord(), Argb(0, v, 0, 0));
    EXPECT_EQ(g.MakeDWord(), Argb(0, 0, v, 0));
    EXPECT_EQ(b.MakeDWord(), Argb(0, 0, 0, v));
    EXPECT_EQ(a.MakeDWord(), Argb(v, 0, 0, 0));
    // All four channels at once, each a different value.
    const uint32_t mixed = Argb(v, 255 - v, (v * 7) & 0xFF, (v * 13 + 5) & 0xFF);
    EXPECT_EQ(color4::FromDWord(mixed).MakeDWord(), mixed);
    // color3 ignores the alpha byte and packs alpha 255.
    EXPECT_EQ(color3::FromDWord(mixed).MakeDWord(), mixed | 0xFF000000u);
    EXPECT_EQ(color3::FromDWord(mixed), color4::FromDWord(mixed).Rgb());
  }
  EXPECT_EQ(color4::FromDWord(0xFFFF0000u), color4(1, 0, 0, 1));
  EXPECT_EQ(color4::FromDWord(0x00000000u), color4(0, 0, 0, 0));
  EXPECT_EQ(color4::FromDWord(0xFFFFFFFFu), color4(1, 1, 1, 1));
}

TEST(Color, NamedConstants) {
  struct Named {
    color3 c3;
    color4 c4;
    color3 rgb;
    uint32_t argb;
  };
  const Named table[] = {
      {color3::Black, color4::Black, {0, 0, 0}, 0xFF000000u},
      {color3::Gray, color4::Gray, {0.5f, 0.5f, 0.5f}, 0xFF808080u},
      {color3::White, color4::White, {1, 1, 1}, 0xFFFFFFFFu},
      {color3::Red, color4::Red, {1, 0, 0}, 0xFFFF0000u},
      {color3::Green, color4::Green, {0, 1, 0}, 0xFF00FF00u},
      {color3::Blue, color4::Blue, {0, 0, 1}, 0xFF0000FFu},
      {color3::Magenta, color4::Magenta, {1, 0, 1}, 0xFFFF00FFu},
      {color3::Cyan, color4::Cyan, {0, 1, 1}, 0xFF00FFFFu},
      {color3::Yellow, color4::Yellow, {1, 1, 0}, 0xFFFFFF00u},
  };
  for (const Named& n : table) {
    EXPECT_EQ(n.c3, n.rgb);
    EXPECT_EQ(n.c4, color4(n.rgb, 1.0f));  // opaque
    EXPECT_EQ(n.c3.MakeDWord(), n.argb);
    EXPECT_EQ(n.c4.MakeDWord(), n.argb);
  }
  // Usable in constant expressions.
  static_assert(color3::Red + color3::Green == color3::Yellow);
  static_assert(color4::Blue.a == 1.0f);
}

TEST(Color, Printing) {
  std::ostringstream os;
  os << color3(0.5f, 0.25f, 1) << " " << color4(0, 1, 0.5f, 0.75f);
  EXPECT_EQ(os.str(), "(0.5, 0.25, 1) (0, 1, 0.5, 0.75)");
}

}  // namespace
}  // namespace gimbal
