// Quake III shader scripts (scripts/*.shader): the tokenizer and a parser for the parts that
// say how a surface is drawn. A script is a list of shaders, each a name and a { } block of
// surface keywords and up to eight { } stage blocks:
//
//   textures/base/glass          // a name, then its block
//   {
//     surfaceparm trans          // keywords take the rest of their line as parameters
//     cull none
//     {
//       map textures/base/glass.tga
//       blendFunc GL_ONE GL_ONE  // or add, filter, blend
//     }
//   }
//
// Tokens are separated by white space; // and /* */ comments are skipped; "quoted text" is one
// token; { and } are tokens of their own wherever they stand ("{map x.tga}" is four tokens).
// Keywords compare case-insensitively, and names are kept in lower case.
//
// Bad input never throws: a shader whose block does not parse (a missing {, a block left open at
// the end of the file, blocks nested deeper than a stage) is dropped with a warning naming the
// file and line, and parsing goes on after it. Memory stays a small multiple of the text: a
// token is cut at kMaxQ3Token bytes, a shader keeps at most kMaxQ3Stages stages, and keywords
// the model does not use are skipped without being stored.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gimbal/math/color.hpp"

namespace gimbal {

inline constexpr size_t kMaxQ3Token = 1024;  // bytes; the game's limit too
inline constexpr size_t kMaxQ3Stages = 8;    // the game's MAX_SHADER_STAGES

// One token and the line (1-based) it starts on.
struct Q3Token {
  std::string_view text;
  int line = 0;
  bool quoted = false;
};

// Splits shader (or any Quake III) text into tokens. The views point into the text, which must
// outlive the tokenizer.
class Q3Tokenizer {
 public:
  explicit Q3Tokenizer(std::string_view text) : text_(text) {}
  // The next token, or nullopt at the end. `sameLine`: only a token on the current line (the
  // parameters of a keyword); nullopt at a line break, which is then left unread.
  std::optional<Q3Token> Next(bool sameLine = false);
  // Skips what is left of the current line (an unused keyword's parameters).
  void SkipLine();
  int Line() const { return line_; }

 private:
  // Skips white space and comments; false when a line break came first and `sameLine` is set.
  bool SkipSpace(bool sameLine);
  std::string_view text_;
  size_t at_ = 0;
  int line_ = 1;
};

// glBlendFunc's factors as a stage names them.
enum class Q3BlendFactor {
  Zero,
  One,
  SrcColor,
  OneMinusSrcColor,
  DstColor,
  OneMinusDstColor,
  SrcAlpha,
  OneMinusSrcAlpha,
  DstAlpha,
  OneMinusDstAlpha,
  SrcAlphaSaturate
};

// alphaFunc: which texel alphas are drawn.
enum class Q3AlphaFunc { None, GT0, LT128, GE128 };

struct Q3Stage {
  // The image: a path (with or without extension), "$lightmap", "$whiteimage", or empty (no map,
  // or a videoMap). animMap's first frame; clampMap sets `clamp`.
  std::string map;
  bool clamp = false;
  bool animated = false;  // from animMap
  bool blended = false;   // a blendFunc was given (else the stage replaces: One, Zero)
  Q3BlendFactor src = Q3BlendFactor::One, dst = Q3BlendFactor::Zero;
  Q3AlphaFunc alphaFunc = Q3AlphaFunc::None;
  bool depthWrite = false;
  // rgbGen: "const" with its colour, "vertex" and "exactVertex" (the vertex colours), "identity"
  // or empty (the default), or another generator's name (waves, entity, lightingDiffuse ...).
  std::string rgbGen;
  std::optional<color3> rgbConst;
  std::optional<float> alphaConst;  // alphaGen const
  // tcMod scale and scroll at time 0, composed in script order: u' = u * scaleU. A scroll moves
  // nothing at time 0 (its offset is rate * time), so only the scales compose; the summed
  // scroll rates are kept for reference.
  float scaleU = 1.0f, scaleV = 1.0f;
  float scrollU = 0.0f, scrollV = 0.0f;
  bool tcGenEnvironment = false;  // tcGen environment (reflections)
  bool IsLightmap() const { return map == "$lightmap"; }
};

struct Q3Shader {
  std::string name;  // lower case
  std::string file;  // where it was defined
  int line = 0;
  std::vector<std::string> surfaceParms;  // lower case, as given
  bool nodraw = false;                    // surfaceparm nodraw
  bool sky = false;                       // surfaceparm sky
  bool fog = false;                       // surfaceparm fog (a fog volume)
  bool twoSided = false;                  // cull none, twosided or disable
  bool portal = false;                    // portal (mirrors, portal views)
  bool polygonOffset = false;             // decals
  std::string skyFarBox;                  // skyParms' first parameter; "" for "-"
  std::vector<Q3Stage> stages;
  bool HasParm(std::string_view parm) const;
};

struct Q3ScriptResult {
  std::vector<Q3Shader> shaders;      // in script order (a repeated name appears twice)
  std::vector<std::string> warnings;  // "file:line: what"
};

// Parses one script's text; `file` names it in warnings and in Q3Shader::file.
Q3ScriptResult ParseQ3Shaders(std::string_view text, const std::string& file);

// Case-insensitive keyword comparison.
bool Q3Equal(std::string_view a, std::string_view b);

}  // namespace gimbal
