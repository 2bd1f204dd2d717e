// libFuzzer target for the .pk3 (ZIP) path: the input is written as an archive and a level is
// read from inside it, so directory records, entry sizes and compressed data all come from the
// fuzzer; so do its shader scripts (scripts/*.shader and shaderlist.txt, which the seed holds).
// Built and run by scripts/fuzz-smoke (make fuzz).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "gimbal/core/error.hpp"
#include "gimbal/io/quake3.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/gimbal-pk3-fuzz-" + std::to_string(::getpid()) + ".pk3";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  } else {
    return 0;
  }
  gimbal::Quake3Options options;
  options.patchLevel = 2;
  try {
    gimbal::LoadQuake3(path + ":maps/seed.bsp", options);
  } catch (const gimbal::LoadError&) {
  }
  return 0;
}
