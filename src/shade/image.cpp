#include "gimbal/shade/image.hpp"

namespace gimbal {

Image::Image(int w, int h, uint32_t fill)
    : width(w), height(h), pixels(size_t(w) * size_t(h), fill) {}

ImageF::ImageF(int w, int h, int c, float fill)
    : width(w), height(h), channels(c), data(size_t(w) * size_t(h) * size_t(c), fill) {}

}  // namespace gimbal
