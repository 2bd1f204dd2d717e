// "No allocation per frame after the first": global operator new, plain and over-aligned (the
// renderer's TriSetup, Chunk and plane records are), is replaced in this test binary to count
// allocations while a renderer draws its second and later frames.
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
// The array forms call these by default; the over-aligned ones are a separate family.
void* operator new(std::size_t size, std::align_val_t align) {
  if (gCounting.load(std::memory_order_relaxed)) gAllocations.fetch_add(1);
  const auto a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size == 0 ? a : size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#endif

namespace gimbal {
namespace {

TEST(RendererAllocation, LaterFramesDoNotAllocate) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the sanitizer owns operator new";
#else
  // The counter sees both families (through a volatile pointer, so that the compiler keeps the
  // allocations).
  struct alignas(64) Wide {
    float v[16];
  };
  gAllocations = 0;
  gCounting = true;
  int* volatile plain = new int(1);
  delete plain;
  Wide* volatile wide = new Wide;
  delete wide;
  gCounting = false;
  ASSERT_EQ(gAllocations.load(), 2);

  const Scene scene = MakeBuiltinScene("showcase");
  // 1 to 4 threads: which worker takes which task changes from frame to frame.
  for (int threads : {1, 2, 4})
    for (Shading shading : {Shading::Flat, Shading::Gouraud, Shading::Phong}) {
      RenderOptions o;
      o.width = 320;
      o.height = 200;
      o.shading = shading;
      o.threads = threads;
      Renderer renderer(o);
      const View view = MakeView(scene.cameras.front(), o.width, o.height);
      Image image;
      ImageF depth;
      RenderStats stats;
      renderer.Render(scene, view, image, &depth, &stats);
      gAllocations = 0;
      gCounting = true;
      for (int frame = 0; frame < 5; ++frame) renderer.Render(scene, view, image, &depth, &stats);
      gCounting = false;
      EXPECT_EQ(gAllocations.load(), 0)
          << "shading " << int(shading) << ", " << threads << " threads";
    }
#endif
}

}  // namespace
}  // namespace gimbal
