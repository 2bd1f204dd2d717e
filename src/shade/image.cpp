#include "gimbal/shade/image.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "gimbal/core/check.hpp"

namespace gimbal {

Image::Image(int w, int h, uint32_t fill)
    : width(w), height(h), pixels(size_t(w) * size_t(h), fill) {}

ImageF::ImageF(int w, int h, int c, float fill)
    : width(w), height(h), channels(c), data(size_t(w) * size_t(h) * size_t(c), fill) {}

void ApplyGammaRamp(Image& image, float gamma, int overbrightBits) {
  GIMBAL_CHECK(gamma > 0.0f && std::isfinite(gamma) && overbrightBits >= 0 && overbrightBits <= 8);
  std::array<uint32_t, 256> ramp;
  for (int i = 0; i < 256; ++i) {
    const double v = 255.0 * std::pow(i / 255.0, 1.0 / double(gamma)) + 0.5;
    ramp[size_t(i)] = std::min<uint32_t>(255u, uint32_t(v) << overbrightBits);
  }
  for (uint32_t& p : image.pixels)
    p = ramp[p & 0xFFu] | ramp[(p >> 8) & 0xFFu] << 8 | ramp[(p >> 16) & 0xFFu] << 16 |
        (p & 0xFF000000u);
}

}  // namespace gimbal
