// libFuzzer target for Quake III shader scripts: the input is one script's text. Every token and
// every shader's stages are walked, so that a view into the text that outlived it, or a stage
// left half-made, shows under the sanitizers. Built and run by scripts/fuzz-smoke (make fuzz).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "gimbal/io/q3_shader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  // Tokens are distinct parts of the text, and so are the stages' map and rgbGen names: neither
  // sum can exceed its size.
  size_t tokenBytes = 0, stageBytes = 0;
  gimbal::Q3Tokenizer tokens(text);
  while (auto t = tokens.Next()) tokenBytes += t->text.size();
  const gimbal::Q3ScriptResult r = gimbal::ParseQ3Shaders(text, "fuzz.shader");
  for (const gimbal::Q3Shader& s : r.shaders)
    for (const gimbal::Q3Stage& st : s.stages) stageBytes += st.map.size() + st.rgbGen.size();
  if (tokenBytes > size || stageBytes > size) __builtin_trap();
  return 0;
}
