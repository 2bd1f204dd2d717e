// libFuzzer target for the .gbsp reader: any input must end in a BspTree or a LoadError, and
// a tree that loads must answer queries without a fault (every index they follow was checked).
// Built and run by scripts/fuzz-smoke (make fuzz).
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "gimbal/bsp/bsp_file.hpp"
#include "gimbal/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const gimbal::BspTree tree = gimbal::LoadBspFromMemory("fuzz.gbsp", std::span(data, size));
    const gimbal::point3 eye(0.3f, 0.5f, -4.0f);
    std::vector<uint32_t> order;
    tree.BackToFront(eye, order);
    for (int i = 0; i < 8; ++i) {
      const gimbal::point3 dir(float(i % 3) - 1.0f, float(i % 2) - 0.5f, 1.0f);
      (void)tree.Intersect(gimbal::ray3(eye, dir));
      (void)tree.IntersectP(gimbal::ray3(eye, dir));
      (void)tree.IsSolid(eye + dir);
      (void)tree.Contact(gimbal::bSphere3(eye + dir * 3.0f, 1.0f));
    }
  } catch (const gimbal::LoadError&) {
  }
  return 0;
}
