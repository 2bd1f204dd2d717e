// Golden images: the built-in scenes in each shading model against reference PNGs in
// tests/raster/golden/, with a tolerance for float differences between compilers. After an
// intended change, look at the new images and regenerate them with
//   GIMBAL_UPDATE_GOLDEN=1 build/release/tests/gimbal_tests --gtest_filter='Golden*'
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "gimbal/io/image.hpp"
#include "gimbal/raster/renderer.hpp"
#include "gimbal/scene/builtin.hpp"

namespace gimbal {
namespace {

struct Golden {
  const char* scene;
  Shading shading;
  const char* file;
};

class GoldenImages : public testing::TestWithParam<Golden> {};

TEST_P(GoldenImages, MatchTheReference) {
  const Golden g = GetParam();
  const Scene scene = MakeBuiltinScene(g.scene);
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  o.shading = g.shading;
  o.threads = 2;
  Image image;
  Renderer(o).Render(scene, MakeView(scene.cameras.front(), o.width, o.height), image);
  const std::string path = std::string(GIMBAL_TEST_DIR) + "/raster/golden/" + g.file;
  if (std::getenv("GIMBAL_UPDATE_GOLDEN") != nullptr) {
    WritePng(path, image);
    GTEST_SKIP() << "wrote " << path;
  }
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing: see the comment on top";
  const Image reference = ReadImage(path);
  ASSERT_EQ(reference.width, image.width);
  ASSERT_EQ(reference.height, image.height);
  size_t off = 0;
  int worst = 0;
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    int d = 0;
    for (int c = 0; c < 3; ++c)
      d = std::max(d, std::abs(int((image.pixels[i] >> (8 * c)) & 0xFFu) -
                               int((reference.pixels[i] >> (8 * c)) & 0xFFu)));
    worst = std::max(worst, d);
    off += d > 2;
  }
  // A few pixels may flip along edges or in highlights; anything more is a change.
  EXPECT_LE(off, image.pixels.size() / 1000) << "worst channel difference " << worst;
}

INSTANTIATE_TEST_SUITE_P(
    Builtin, GoldenImages,
    testing::Values(Golden{"showcase", Shading::Flat, "showcase_flat.png"},
                    Golden{"showcase", Shading::Gouraud, "showcase_gouraud.png"},
                    Golden{"showcase", Shading::Phong, "showcase_phong.png"},
                    Golden{"showcase", Shading::Normals, "showcase_normals.png"},
                    Golden{"showcase", Shading::Depth, "showcase_depth.png"},
                    Golden{"cornell", Shading::Phong, "cornell_phong.png"},
                    Golden{"cornell", Shading::Gouraud, "cornell_gouraud.png"}),
    [](const testing::TestParamInfo<Golden>& p) {
      std::string name = p.param.file;
      return name.substr(0, name.find('.'));
    });

}  // namespace
}  // namespace gimbal
