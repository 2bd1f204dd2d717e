// libFuzzer target for Quake III shader scripts: the input is one script's text. Every token and
// every shader's stages are walked, so that a view into the text that outlived it, or a stage
// left half-made, shows under the sanitizers. Built and run by scripts/fuzz-smoke (make fuzz).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "gimbal/io/q3_shader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  size_t bytes = 0;
  gimbal::Q3Tokenizer tokens(text);
  while (auto t = tokens.Next()) bytes += t->text.size();
  const gimbal::Q3ScriptResult r = gimbal::ParseQ3Shaders(text, "fuzz.shader");
  for (const gimbal::Q3Shader& s : r.shaders)
    for (const gimbal::Q3Stage& st : s.stages) bytes += st.map.size() + st.rgbGen.size();
  return bytes > size ? 1 : 0;  // tokens are parts of the text: never more bytes than it holds
}
