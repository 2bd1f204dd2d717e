// Golden images: the built-in scenes in each shading model against reference PNGs in
// tests/raster/golden/, with a tolerance for float differences between compilers. After an
// intended change, look at the new images and regenerate them with
//   GIMBAL_UPDATE_GOLDEN=1 build/release/tests/gimbal_tests --gtest_filter='Golden*'
#include <algorithm>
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
  // Two bounds. Pixels whose channels differ by more than 2 from the reference's pixel: at most
  // one in a thousand (an edge that moved by a pixel, a highlight on a rounding boundary). And
  // the worst difference once an edge may move: each pixel against the nearest of the
  // reference's 3 x 3 pixels around it, at most 2 anywhere, so that a single pixel of a wrong
  // colour fails.
  auto channelDiff = [](uint32_t a, uint32_t b) {
    int d = 0;
    for (int c = 0; c < 3; ++c)
      d = std::max(d, std::abs(int((a >> (8 * c)) & 0xFFu) - int((b >> (8 * c)) & 0xFFu)));
    return d;
  };
  size_t off = 0;
  int worst = 0, worstX = 0, worstY = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const uint32_t p = image.At(x, y);
      off += channelDiff(p, reference.At(x, y)) > 2;
      int nearest = 255;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int rx = x + dx, ry = y + dy;
          if (rx >= 0 && ry >= 0 && rx < image.width && ry < image.height)
            nearest = std::min(nearest, channelDiff(p, reference.At(rx, ry)));
        }
      if (nearest > worst) {
        worst = nearest;
        worstX = x;
        worstY = y;
      }
    }
  }
  EXPECT_LE(off, image.pixels.size() / 1000) << "pixels differing by more than 2";
  EXPECT_LE(worst, 2) << "worst difference, an edge allowed to move by a pixel, at (" << worstX
                      << ", " << worstY << ")";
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
