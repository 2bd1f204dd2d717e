#include "gimbal/io/image.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "gimbal/core/error.hpp"

namespace gimbal {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("gimbal_image_test_" + name)).string();
}

// The image's RGBA8 and the seed's D3DCOLOR (MakeDWord) are two layouts of one colour: the same
// four bytes, R, G, B, A in memory for the image, B, G, R, A for D3DCOLOR.
TEST(Image, PixelsAreRgbaBytesWhereMakeDWordIsArgb) {
  const color4 c(10 / 255.0f, 20 / 255.0f, 30 / 255.0f, 40 / 255.0f);
  const uint32_t rgba = Image::PackRgba8(c), argb = c.MakeDWord();
  unsigned char bytes[4];
  std::memcpy(bytes, &rgba, 4);
  EXPECT_EQ(bytes[0], 10);
  EXPECT_EQ(bytes[1], 20);
  EXPECT_EQ(bytes[2], 30);
  EXPECT_EQ(bytes[3], 40);
  EXPECT_EQ(argb, 0x280A141Eu);
  EXPECT_EQ(rgba, 0x281E140Au);
  EXPECT_EQ(Image::UnpackRgba8(rgba).MakeDWord(), argb);
}

TEST(Image, PackIsRgbaByteOrderWithRounding) {
  EXPECT_EQ(Image::PackRgba8({1.0f, 0.0f, 0.0f, 1.0f}), 0xFF0000FFu);
  EXPECT_EQ(Image::PackRgba8({0.0f, 0.5f, 0.0f, 0.0f}), 0x00008000u);
  EXPECT_EQ(Image::PackRgba8({2.0f, -1.0f, 0.0f, 1.0f}), 0xFF0000FFu);  // saturated
  EXPECT_TRUE(ApproxEqual(Image::UnpackRgba8(0x80FF4000u),
                          color4(0.0f, 64 / 255.0f, 1.0f, 128 / 255.0f), 1e-6f));
}

TEST(Image, PngRoundTripsThroughTheDecoder) {
  Image img(5, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x)
      img.At(x, y) = uint32_t(x * 40) | uint32_t(y * 90) << 8 | 0x7F0000u | 0xFF000000u;
  const std::string path = TempPath("rt.png");
  WritePng(path, img);
  const Image back = ReadImage(path);
  ASSERT_EQ(back.width, 5);
  ASSERT_EQ(back.height, 3);
  EXPECT_EQ(back.pixels, img.pixels);
  std::remove(path.c_str());
}

TEST(Image, PfmRoundTripsExactlyAndStoresRowsBottomUp) {
  ImageF img(3, 2, 1);
  for (int i = 0; i < 6; ++i) img.data[size_t(i)] = 0.25f * float(i) - 1e-7f;
  const std::string path = TempPath("rt.pfm");
  WritePfm(path, img);
  const ImageF back = ReadPfm(path);
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.channels, 1);
  EXPECT_EQ(back.data, img.data);
  // The first stored row is the bottom one (y = 1).
  std::ifstream in(path, std::ios::binary);
  std::string header(std::istreambuf_iterator<char>(in), {});
  const size_t dataStart = header.size() - 6 * sizeof(float);
  float first;
  std::memcpy(&first, header.data() + dataStart, sizeof first);
  EXPECT_EQ(first, img.At(0, 1));
  EXPECT_EQ(header.substr(0, 3), "Pf\n");
  std::remove(path.c_str());
}

TEST(Image, BadFilesAreLoadErrorsNamingTheFile) {
  const std::string path = TempPath("bad.png");
  {
    std::ofstream out(path, std::ios::binary);
    out << "not an image at all";
  }
  try {
    ReadImage(path);
    FAIL() << "expected LoadError";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot decode"), std::string::npos);
  }
  EXPECT_THROW(ReadPfm(path), LoadError);
  EXPECT_THROW(ReadImage(TempPath("missing.png")), LoadError);
  EXPECT_THROW(WritePng("/nonexistent-dir/x.png", Image(2, 2)), LoadError);
  EXPECT_THROW(WritePfm(TempPath("x.pfm"), ImageF(2, 2, 2)), LoadError);  // 2 channels
  std::remove(path.c_str());
}

TEST(Image, TruncatedPfmIsRefused) {
  const std::string path = TempPath("short.pfm");
  {
    std::ofstream out(path, std::ios::binary);
    out << "Pf\n4 4\n-1\n" << std::string(20, '\0');
  }
  EXPECT_THROW(ReadPfm(path), LoadError);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace gimbal
