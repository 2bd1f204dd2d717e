// libFuzzer target for the JSON scene file reader: any input must end in a Scene or a
// LoadError. Nested scenes resolve against a folder that does not exist, so they fail cleanly.
// Built and run by scripts/fuzz-smoke (make fuzz).
#include <cstddef>
#include <cstdint>
#include <string>

#include "gimbal/core/error.hpp"
#include "gimbal/io/scene_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    gimbal::ParseSceneFile("fuzz.json", text, "/nonexistent-gimbal-fuzz");
  } catch (const gimbal::LoadError&) {
  }
  return 0;
}
