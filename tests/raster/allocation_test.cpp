// "No allocation per frame after the first": global operator new is replaced in this test
// binary to count allocations while a renderer draws its second and later frames.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "gimbal/raster/renderer.hpp"
#include "gimbal/scene/builtin.hpp"

namespace {
std::atomic<bool> gCounting{false};
std::atomic<long> gAllocations{0};
}  // namespace

#if !defined(__SANITIZE_ADDRESS__)
// GCC pairs new-expressions with the standard operator and flags the free() below: it is the
// matching release for this file's malloc-based replacement.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  if (gCounting.load(std::memory_order_relaxed)) gAllocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace gimbal {
namespace {

TEST(RendererAllocation, LaterFramesDoNotAllocate) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the sanitizer owns operator new";
#else
  const Scene scene = MakeBuiltinScene("showcase");
  for (Shading shading : {Shading::Flat, Shading::Gouraud, Shading::Phong}) {
    RenderOptions o;
    o.width = 320;
    o.height = 200;
    o.shading = shading;
    o.threads = 2;
    Renderer renderer(o);
    const View view = MakeView(scene.cameras.front(), o.width, o.height);
    Image image;
    ImageF depth;
    RenderStats stats;
    renderer.Render(scene, view, image, &depth, &stats);
    gAllocations = 0;
    gCounting = true;
    for (int frame = 0; frame < 3; ++frame) renderer.Render(scene, view, image, &depth, &stats);
    gCounting = false;
    EXPECT_EQ(gAllocations.load(), 0) << "shading " << int(shading);
  }
#endif
}

}  // namespace
}  // namespace gimbal
