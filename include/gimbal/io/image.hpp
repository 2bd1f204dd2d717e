// Image files: PNG goes through stb_image_write, PFM (portable float map) is written and read
// directly, other formats are decoded by stb_image. The image types are shade's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "gimbal/shade/image.hpp"

namespace gimbal {

// Each throws LoadError naming the file when it cannot be written or read.
void WritePng(const std::string& path, const Image& image);
// PFM: "Pf" (1 channel) or "PF" (3), little-endian (scale -1), rows bottom to top as the
// format requires.
void WritePfm(const std::string& path, const ImageF& image);
ImageF ReadPfm(const std::string& path);
// PNG, JPEG, TGA, BMP ... through stb_image, as RGBA8.
Image ReadImage(const std::string& path);
// `name` is used in errors. Images wider or taller than `maxSide` are refused from their header,
// before any pixel memory is allocated.
Image DecodeImage(const std::string& name, const uint8_t* bytes, size_t size, int maxSide = 16384);

}  // namespace gimbal
