// Uses an installed gimbal through its umbrella header; exits non-zero if anything is off.
#include <cstdio>
#include <cstring>

#include <gimbal/gimbal.hpp>

int main() {
  using namespace gimbal;
  const matrix4 m = matrix4::YRot(0.5f) * matrix4::Translation({1.0f, 2.0f, 3.0f});
  const auto inv = matrix4::InverseGeneral(m);
  if (!inv || !ApproxEqual(m * *inv, matrix4::Identity, 1e-5f)) {
    std::puts("consumer: inverse failed");
    return 1;
  }
  if (std::strcmp(Version(), GIMBAL_VERSION_STRING) != 0) {
    std::puts("consumer: header and library versions differ");
    return 1;
  }
  // The scene and raster modules through the installed package: a built-in scene, drawn.
  const Scene scene = MakeBuiltinScene("cube");
  RenderOptions options;
  options.width = 32;
  options.height = 24;
  options.threads = 2;
  Renderer renderer(options);
  Image image;
  renderer.Render(scene, MakeView(scene.cameras.front(), 32, 24), image);
  if (image.At(16, 12) == Image::PackRgba8(options.background)) {
    std::puts("consumer: the cube was not drawn");
    return 1;
  }
  std::printf("consumer: gimbal %s works\n", Version());
  return 0;
}
