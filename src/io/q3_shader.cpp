// Quake III shader scripts: the tokenizer and the parser (see q3_shader.hpp).
#include "gimbal/io/q3_shader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

namespace gimbal {

bool Q3Equal(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

bool Q3Shader::HasParm(std::string_view parm) const {
  return std::any_of(surfaceParms.begin(), surfaceParms.end(),
                     [&](const std::string& p) { return Q3Equal(p, parm); });
}

bool Q3Tokenizer::SkipSpace(bool sameLine) {
  const size_t n = text_.size();
  while (at_ < n) {
    const char c = text_[at_];
    if (c == '\n') {
      if (sameLine) return false;
      ++line_;
      ++at_;
    } else if (static_cast<unsigned char>(c) <= ' ') {
      ++at_;
    } else if (c == '/' && at_ + 1 < n && text_[at_ + 1] == '/') {
      while (at_ < n && text_[at_] != '\n') ++at_;
    } else if (c == '/' && at_ + 1 < n && text_[at_ + 1] == '*') {
      // A block comment; one that never ends runs to the end of the text.
      const int before = line_;
      at_ += 2;
      while (at_ < n && !(text_[at_] == '*' && at_ + 1 < n && text_[at_ + 1] == '/')) {
        if (text_[at_] == '\n') ++line_;
        ++at_;
      }
      at_ = std::min(n, at_ + 2);
      if (sameLine && line_ != before) return false;
    } else {
      return true;
    }
  }
  return true;
}

std::optional<Q3Token> Q3Tokenizer::Next(bool sameLine) {
  if (!SkipSpace(sameLine) || at_ >= text_.size()) return std::nullopt;
  const size_t n = text_.size();
  Q3Token t;
  t.line = line_;
  const char c = text_[at_];
  if (c == '{' || c == '}') {
    t.text = text_.substr(at_++, 1);
    return t;
  }
  size_t start = at_, end;
  if (c == '"') {
    // Up to the closing quote, or the end of the line when there is none.
    t.quoted = true;
    start = ++at_;
    while (at_ < n && text_[at_] != '"' && text_[at_] != '\n') ++at_;
    end = at_;
    if (at_ < n && text_[at_] == '"') ++at_;
  } else {
    while (at_ < n) {
      const char d = text_[at_];
      if (static_cast<unsigned char>(d) <= ' ' || d == '{' || d == '}' || d == '"') break;
      if (d == '/' && at_ + 1 < n && (text_[at_ + 1] == '/' || text_[at_ + 1] == '*')) break;
      ++at_;
    }
    end = at_;
  }
  t.text = text_.substr(start, std::min(end - start, kMaxQ3Token));
  return t;
}

void Q3Tokenizer::SkipLine() {
  while (at_ < text_.size() && text_[at_] != '\n') ++at_;
}

namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

bool IsBrace(const Q3Token& t, char brace) {
  return !t.quoted && t.text.size() == 1 && t.text[0] == brace;
}

// A number from a token, parentheses around it ignored ("(0.5" and "0.5)" are 0.5).
std::optional<float> Number(std::string_view s) {
  while (!s.empty() && s.front() == '(') s.remove_prefix(1);
  while (!s.empty() && s.back() == ')') s.remove_suffix(1);
  if (s.empty()) return std::nullopt;
  // strtof wants a terminated string: tokens are short (kMaxQ3Token).
  const std::string z(s);
  char* end = nullptr;
  const float v = std::strtof(z.c_str(), &end);
  if (end != z.c_str() + z.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<Q3BlendFactor> Factor(std::string_view s) {
  struct Named {
    const char* name;
    Q3BlendFactor factor;
  };
  static constexpr Named kFactors[] = {
      {"gl_zero", Q3BlendFactor::Zero},
      {"gl_one", Q3BlendFactor::One},
      {"gl_src_color", Q3BlendFactor::SrcColor},
      {"gl_one_minus_src_color", Q3BlendFactor::OneMinusSrcColor},
      {"gl_dst_color", Q3BlendFactor::DstColor},
      {"gl_one_minus_dst_color", Q3BlendFactor::OneMinusDstColor},
      {"gl_src_alpha", Q3BlendFactor::SrcAlpha},
      {"gl_one_minus_src_alpha", Q3BlendFactor::OneMinusSrcAlpha},
      {"gl_dst_alpha", Q3BlendFactor::DstAlpha},
      {"gl_one_minus_dst_alpha", Q3BlendFactor::OneMinusDstAlpha},
      {"gl_src_alpha_saturate", Q3BlendFactor::SrcAlphaSaturate},
  };
  for (const Named& f : kFactors)
    if (Q3Equal(s, f.name)) return f.factor;
  return std::nullopt;
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& file) : tok_(text), file_(file) {}

  Q3ScriptResult Run() {
    while (auto t = Take()) {
      if (IsBrace(*t, '{')) {
        Warn(t->line, "a block without a shader name");
        if (!SkipBlock()) break;
        continue;
      }
      if (IsBrace(*t, '}')) {
        Warn(t->line, "'}' outside any block");
        continue;
      }
      Q3Shader s;
      s.name = Lower(t->text);
      s.file = file_;
      s.line = t->line;
      auto open = Take();
      if (!open) {
        Warn(t->line, "shader \"" + s.name + "\" has no block");
        break;
      }
      if (!IsBrace(*open, '{')) {
        Warn(open->line, "expected '{' after shader \"" + s.name + "\"");
        pending_ = open;  // perhaps the next shader's name
        continue;
      }
      if (ShaderBody(s)) result_.shaders.push_back(std::move(s));
    }
    return std::move(result_);
  }

 private:
  std::optional<Q3Token> Take(bool sameLine = false) {
    if (pending_) {
      // A pending token was read on its own terms; on the same line only if it is.
      if (sameLine && pending_->line != tok_.Line()) return std::nullopt;
      auto t = pending_;
      pending_.reset();
      return t;
    }
    return tok_.Next(sameLine);
  }
  // The next parameter on this line; a brace is left for the block structure.
  std::optional<std::string_view> Param() {
    auto t = Take(true);
    if (!t) return std::nullopt;
    if (IsBrace(*t, '{') || IsBrace(*t, '}')) {
      pending_ = t;
      return std::nullopt;
    }
    return t->text;
  }
  void RestOfLine() {
    while (Param()) {
    }
  }
  void Warn(int line, const std::string& what) {
    // Bounded: a script of nothing but errors keeps a few hundred messages.
    if (result_.warnings.size() < 256)
      result_.warnings.push_back(file_ + ":" + std::to_string(line) + ": " + what);
  }
  // After a '{': up to its matching '}'. False at the end of the text.
  bool SkipBlock() {
    size_t depth = 1;
    while (auto t = Take()) {
      if (IsBrace(*t, '{')) ++depth;
      if (IsBrace(*t, '}') && --depth == 0) return true;
    }
    return false;
  }

  // After the shader's '{'. False (with a warning) when the shader is dropped.
  bool ShaderBody(Q3Shader& s) {
    for (;;) {
      auto t = Take();
      if (!t) {
        Warn(s.line, "shader \"" + s.name + "\": block not closed before the end of the file");
        return false;
      }
      if (IsBrace(*t, '}')) return true;
      if (IsBrace(*t, '{')) {
        Q3Stage stage;
        const int at = t->line;
        const int status = StageBody(stage);
        if (status < 0) {
          Warn(at, "shader \"" + s.name + "\": stage block not closed before the end of the file");
          return false;
        }
        if (status == 0) {
          Warn(at, "shader \"" + s.name + "\": a block inside a stage");
          // Resynchronise after the shader's closing brace: the nested block, the stage's rest,
          // then the shader's.
          SkipBlock() && SkipBlock() && SkipBlock();
          return false;
        }
        if (s.stages.size() < kMaxQ3Stages) s.stages.push_back(std::move(stage));
        continue;
      }
      Keyword(s, t->text);
      RestOfLine();
    }
  }

  void Keyword(Q3Shader& s, std::string_view k) {
    if (Q3Equal(k, "surfaceparm")) {
      if (auto p = Param()) {
        std::string parm = Lower(*p);
        if (parm == "nodraw") s.nodraw = true;
        if (parm == "sky") s.sky = true;
        if (parm == "fog") s.fog = true;
        if (s.surfaceParms.size() < 64) s.surfaceParms.push_back(std::move(parm));
      }
    } else if (Q3Equal(k, "cull")) {
      if (auto p = Param())
        s.twoSided = Q3Equal(*p, "none") || Q3Equal(*p, "twosided") || Q3Equal(*p, "disable");
    } else if (Q3Equal(k, "skyparms")) {
      if (auto p = Param()) s.skyFarBox = *p == "-" ? std::string() : std::string(*p);
    } else if (Q3Equal(k, "portal")) {
      s.portal = true;
    } else if (Q3Equal(k, "polygonoffset")) {
      s.polygonOffset = true;
    }
  }

  // After a stage's '{': 1 at its '}', 0 at a nested '{' (left unread past it), -1 at the end.
  int StageBody(Q3Stage& st) {
    for (;;) {
      auto t = Take();
      if (!t) return -1;
      if (IsBrace(*t, '}')) return 1;
      if (IsBrace(*t, '{')) return 0;
      StageKeyword(st, t->text, t->line);
      RestOfLine();
    }
  }

  void StageKeyword(Q3Stage& st, std::string_view k, int line) {
    if (Q3Equal(k, "map") || Q3Equal(k, "clampmap")) {
      if (auto p = Param()) {
        st.map = std::string(*p);
        st.clamp = Q3Equal(k, "clampmap");
        st.animated = false;
      }
    } else if (Q3Equal(k, "animmap")) {
      Param();  // the frequency
      if (auto p = Param()) {
        st.map = std::string(*p);
        st.animated = true;
      }
    } else if (Q3Equal(k, "videomap")) {
      st.map.clear();
    } else if (Q3Equal(k, "blendfunc")) {
      auto a = Param();
      if (!a) return;
      st.blended = true;
      if (Q3Equal(*a, "add")) {
        st.src = st.dst = Q3BlendFactor::One;
      } else if (Q3Equal(*a, "filter")) {
        st.src = Q3BlendFactor::DstColor;
        st.dst = Q3BlendFactor::Zero;
      } else if (Q3Equal(*a, "blend")) {
        st.src = Q3BlendFactor::SrcAlpha;
        st.dst = Q3BlendFactor::OneMinusSrcAlpha;
      } else {
        const auto src = Factor(*a);
        const auto b = Param();
        const auto dst = b ? Factor(*b) : std::nullopt;
        if (!src || !dst) {
          Warn(line,
               "unknown blendFunc \"" + std::string(*a) + (b ? " " + std::string(*b) : "") + "\"");
          st.blended = false;
          return;
        }
        st.src = *src;
        st.dst = *dst;
      }
    } else if (Q3Equal(k, "alphafunc")) {
      if (auto p = Param()) {
        if (Q3Equal(*p, "gt0")) st.alphaFunc = Q3AlphaFunc::GT0;
        if (Q3Equal(*p, "lt128")) st.alphaFunc = Q3AlphaFunc::LT128;
        if (Q3Equal(*p, "ge128")) st.alphaFunc = Q3AlphaFunc::GE128;
      }
    } else if (Q3Equal(k, "depthwrite")) {
      st.depthWrite = true;
    } else if (Q3Equal(k, "rgbgen")) {
      if (auto p = Param()) {
        st.rgbGen = Lower(*p);
        if (st.rgbGen == "const") {
          float c[3];
          int got = 0;
          while (got < 3) {
            auto q = Param();
            if (!q) break;
            if (auto v = Number(*q)) c[got++] = std::clamp(*v, 0.0f, 1.0f);
          }
          if (got == 3)
            st.rgbConst = color3(c[0], c[1], c[2]);
          else
            Warn(line, "rgbGen const needs ( r g b )");
        }
      }
    } else if (Q3Equal(k, "alphagen")) {
      auto p = Param();
      if (p && Q3Equal(*p, "const")) {
        auto q = Param();
        if (auto v = q ? Number(*q) : std::nullopt) st.alphaConst = std::clamp(*v, 0.0f, 1.0f);
      }
    } else if (Q3Equal(k, "tcgen")) {
      auto p = Param();
      st.tcGenEnvironment = p && Q3Equal(*p, "environment");
    } else if (Q3Equal(k, "tcmod")) {
      auto p = Param();
      if (!p) return;
      const bool scale = Q3Equal(*p, "scale"), scroll = Q3Equal(*p, "scroll");
      if (!scale && !scroll) return;
      auto a = Param();
      auto b = a ? Param() : std::nullopt;
      const auto u = a ? Number(*a) : std::nullopt, v = b ? Number(*b) : std::nullopt;
      if (!u || !v) {
        Warn(line, "tcMod " + std::string(*p) + " needs two numbers");
        return;
      }
      if (scale) {
        st.scaleU *= *u;
        st.scaleV *= *v;
        st.scrollU *= *u;  // a later scale scales the earlier scroll too
        st.scrollV *= *v;
      } else {
        st.scrollU += *u;
        st.scrollV += *v;
      }
    }
  }

  Q3Tokenizer tok_;
  const std::string& file_;
  std::optional<Q3Token> pending_;
  Q3ScriptResult result_;
};

}  // namespace

Q3ScriptResult ParseQ3Shaders(std::string_view text, const std::string& file) {
  return Parser(text, file).Run();
}

}  // namespace gimbal
