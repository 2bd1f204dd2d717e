// libFuzzer target for the Quake III BSP reader: parses the input from memory and accepts
// LoadError; anything else (a crash, a sanitizer report, another exception) is a bug. A level
// that loads then has its collision world swept and slid through (collide must take whatever
// the reader accepts).
// Not part of the CMake build. Build and run from the repository root (after a configure so
// that build/release/include/gimbal/core/version.hpp exists):
//   clang++-14 -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -Iinclude \
//     -Ibuild/release/include -isystem /usr/include/stb fuzz/bsp_fuzzer.cpp src/io/quake3.cpp \
//     src/io/pk3.cpp src/scene/scene.cpp src/collide/*.cpp src/math/*.cpp src/core/*.cpp \
//     -lzip -lstb \
//     -o /tmp/bsp_fuzzer
//   /tmp/bsp_fuzzer -max_total_time=60 -rss_limit_mb=1024 /tmp/bsp_corpus
#include <cstddef>
#include <cstdint>
#include <span>

#include "gimbal/collide/brush_trace.hpp"
#include "gimbal/core/error.hpp"
#include "gimbal/io/quake3.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  gimbal::Quake3Options options;
  options.patchLevel = 3;  // keeps each run quick; sizes are still fully validated
  gimbal::Quake3Stats stats;
  gimbal::Scene scene;
  try {
    scene = gimbal::LoadQuake3FromMemory("fuzz.bsp", std::span<const uint8_t>(data, size), options,
                                         &stats);
  } catch (const gimbal::LoadError&) {
    return 0;
  }
  const gimbal::BrushTracer tracer(scene);
  const gimbal::aabb3 box = scene.Bounds();
  if (box.IsEmpty()) return 0;
  const gimbal::point3 lo = box.min, hi = box.max, mid = (lo + hi) * 0.5f;
  for (float r : {0.0f, 16.0f}) {
    tracer.Sweep(lo, hi, r);
    tracer.Sweep(hi, lo, r);
    tracer.Sweep(mid, mid, r);
    gimbal::SlideMove(tracer, mid, (hi - lo) * 2.0f, r, 1.0f / 60.0f);
  }
  return 0;
}
