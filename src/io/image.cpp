// PNG through stb_image_write, PFM by hand (a twelve-byte header and raw floats), decoding
// through stb_image.
#include "gimbal/io/image.hpp"

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>

#include "gimbal/core/error.hpp"

namespace gimbal {
namespace {

constexpr int kMaxSide = 1 << 15;  // images larger than 32768 on a side are refused

void CheckSize(const std::string& path, int w, int h) {
  if (w <= 0 || h <= 0 || w > kMaxSide || h > kMaxSide)
    throw LoadError(
        path, "image size " + std::to_string(w) + "x" + std::to_string(h) + " is out of range");
}

}  // namespace

void WritePng(const std::string& path, const Image& image) {
  CheckSize(path, image.width, image.height);
  if (image.pixels.size() != size_t(image.width) * size_t(image.height))
    throw LoadError(path, "pixel count does not match the image size");
  if (!stbi_write_png(path.c_str(), image.width, image.height, 4, image.pixels.data(),
                      image.width * 4))
    throw LoadError(path, "cannot write the PNG file");
}

void WritePfm(const std::string& path, const ImageF& image) {
  CheckSize(path, image.width, image.height);
  if (image.channels != 1 && image.channels != 3)
    throw LoadError(path, "PFM holds 1 or 3 channels, not " + std::to_string(image.channels));
  std::ofstream out(path, std::ios::binary);
  if (!out) throw LoadError(path, "cannot open for writing");
  out << (image.channels == 1 ? "Pf" : "PF") << "\n"
      << image.width << " " << image.height << "\n-1\n";
  const size_t row = size_t(image.width) * size_t(image.channels);
  for (int y = image.height - 1; y >= 0; --y)
    out.write(reinterpret_cast<const char*>(image.data.data() + size_t(y) * row),
              std::streamsize(row * sizeof(float)));
  if (!out) throw LoadError(path, "write failed");
}

ImageF ReadPfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LoadError(path, "cannot open");
  std::string magic;
  int w = 0, h = 0;
  double scale = 0.0;
  in >> magic >> w >> h >> scale;
  if (!in || (magic != "Pf" && magic != "PF")) throw LoadError::AtOffset(path, "not a PFM file", 0);
  CheckSize(path, w, h);
  if (scale >= 0.0) throw LoadError(path, "big-endian PFM is not supported");
  in.get();  // the single whitespace byte before the data
  const uint64_t dataStart = uint64_t(in.tellg());
  ImageF image(w, h, magic == "Pf" ? 1 : 3);
  const size_t row = size_t(w) * size_t(image.channels);
  for (int y = h - 1; y >= 0; --y) {
    in.read(reinterpret_cast<char*>(image.data.data() + size_t(y) * row),
            std::streamsize(row * sizeof(float)));
    if (!in)
      throw LoadError::AtOffset(path, "truncated pixel data",
                                dataStart + uint64_t(h - 1 - y) * row * sizeof(float));
  }
  return image;
}

Image DecodeImage(const std::string& name, const uint8_t* bytes, size_t size, int maxSide) {
  if (size > size_t(1) << 30) throw LoadError(name, "image file is larger than 1 GiB");
  int w = 0, h = 0, n = 0;
  // Refuse oversized images from their header before decoding allocates for them.
  if (!stbi_info_from_memory(bytes, int(size), &w, &h, &n))
    throw LoadError(name, std::string("cannot decode image: ") + stbi_failure_reason());
  CheckSize(name, w, h);
  if (w > maxSide || h > maxSide)
    throw LoadError(name, "image size " + std::to_string(w) + "x" + std::to_string(h) +
                              " exceeds the limit of " + std::to_string(maxSide));
  std::unique_ptr<stbi_uc, void (*)(void*)> data(
      stbi_load_from_memory(bytes, int(size), &w, &h, &n, 4), stbi_image_free);
  if (!data) throw LoadError(name, std::string("cannot decode image: ") + stbi_failure_reason());
  Image image(w, h);
  std::memcpy(image.pixels.data(), data.get(), image.pixels.size() * 4);
  return image;
}

Image ReadImage(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LoadError(path, "cannot open");
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  return DecodeImage(path, bytes.data(), bytes.size());
}

}  // namespace gimbal
