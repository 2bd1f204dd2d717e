#include "gimbal/io/q3_shader.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace gimbal {
namespace {

std::vector<std::string> Tokens(std::string_view text) {
  Q3Tokenizer t(text);
  std::vector<std::string> out;
  while (auto k = t.Next()) out.emplace_back(k->text);
  return out;
}

TEST(Q3Tokenizer, CommentsQuotesAndBraces) {
  const std::vector<std::string> want = {"a", "{", "map", "x.tga", "}", "b c", "d", "}", "e"};
  EXPECT_EQ(Tokens("a{map x.tga}// gone { }\n\"b c\" /* gone\n { */ d} e"), want);
  EXPECT_EQ(Tokens(""), std::vector<std::string>{});
  EXPECT_EQ(Tokens("/* never closed { map"), std::vector<std::string>{});
  EXPECT_EQ(Tokens("x//y"), std::vector<std::string>{"x"});
  EXPECT_EQ(Tokens("\"open quote\nnext"), (std::vector<std::string>{"open quote", "next"}));
}

TEST(Q3Tokenizer, LinesAndSameLine) {
  Q3Tokenizer t("one two\n/* a\nb */ three\n\n  four");
  auto a = t.Next();
  ASSERT_TRUE(a);
  EXPECT_EQ(a->line, 1);
  auto b = t.Next(true);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->text, "two");
  EXPECT_FALSE(t.Next(true));  // the line ends
  auto c = t.Next();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->text, "three");
  EXPECT_EQ(c->line, 3);
  auto d = t.Next();
  ASSERT_TRUE(d);
  EXPECT_EQ(d->line, 5);
  EXPECT_FALSE(t.Next());
}

TEST(Q3Tokenizer, LongTokensAreCut) {
  const std::string big(5000, 'x');
  const auto toks = Tokens(big + " y");
  ASSERT_EQ(toks.size(), 2u);
  EXPECT_EQ(toks[0].size(), kMaxQ3Token);
  EXPECT_EQ(toks[1], "y");
}

const char* kScript = R"(
// a comment before everything
textures/base/Glass
{
	qer_editorimage textures/base/glass.tga
	surfaceparm trans
	CULL none
	{
		map $lightmap
	}
	{ MAP textures/base/glass.tga
		blendFunc GL_ONE GL_ONE_MINUS_SRC_ALPHA
		alphaFunc ge128
		rgbGen const ( 0.5 0.25 1 )
		alphaGen const 0.75
		tcMod scroll 1 2
		tcMod scale 2 4
	}
}
textures/sky/s1 { surfaceparm sky
  skyParms env/s1 512 - {map textures/sky/c.tga
  blendfunc add } }
anim
{
	{
		animMap 10 textures/a1.tga textures/a2.tga
		blendfunc filter
	}
	{
		clampMap "textures/with space.tga"
		blendfunc blend
	}
}
)";

TEST(Q3Shader, ParsesStagesAndKeywords) {
  const Q3ScriptResult r = ParseQ3Shaders(kScript, "scripts/t.shader");
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  ASSERT_EQ(r.shaders.size(), 3u);
  const Q3Shader& g = r.shaders[0];
  EXPECT_EQ(g.name, "textures/base/glass");
  EXPECT_EQ(g.line, 3);
  EXPECT_EQ(g.file, "scripts/t.shader");
  EXPECT_TRUE(g.twoSided);
  EXPECT_TRUE(g.HasParm("TRANS"));
  EXPECT_FALSE(g.nodraw || g.sky);
  ASSERT_EQ(g.stages.size(), 2u);
  EXPECT_TRUE(g.stages[0].IsLightmap());
  const Q3Stage& s = g.stages[1];
  EXPECT_EQ(s.map, "textures/base/glass.tga");
  EXPECT_TRUE(s.blended);
  EXPECT_EQ(s.src, Q3BlendFactor::One);
  EXPECT_EQ(s.dst, Q3BlendFactor::OneMinusSrcAlpha);
  EXPECT_EQ(s.alphaFunc, Q3AlphaFunc::GE128);
  ASSERT_TRUE(s.rgbConst);
  EXPECT_FLOAT_EQ(s.rgbConst->g, 0.25f);
  ASSERT_TRUE(s.alphaConst);
  EXPECT_FLOAT_EQ(*s.alphaConst, 0.75f);
  EXPECT_FLOAT_EQ(s.scaleU, 2.0f);
  EXPECT_FLOAT_EQ(s.scaleV, 4.0f);
  EXPECT_FLOAT_EQ(s.scrollV, 8.0f);  // the scroll, then scaled

  const Q3Shader& k = r.shaders[1];
  EXPECT_TRUE(k.sky);
  EXPECT_EQ(k.skyFarBox, "env/s1");
  ASSERT_EQ(k.stages.size(), 1u);
  EXPECT_EQ(k.stages[0].map, "textures/sky/c.tga");
  EXPECT_EQ(k.stages[0].dst, Q3BlendFactor::One);

  const Q3Shader& a = r.shaders[2];
  ASSERT_EQ(a.stages.size(), 2u);
  EXPECT_EQ(a.stages[0].map, "textures/a1.tga");
  EXPECT_TRUE(a.stages[0].animated);
  EXPECT_EQ(a.stages[0].src, Q3BlendFactor::DstColor);
  EXPECT_EQ(a.stages[0].dst, Q3BlendFactor::Zero);
  EXPECT_EQ(a.stages[1].map, "textures/with space.tga");
  EXPECT_TRUE(a.stages[1].clamp);
  EXPECT_EQ(a.stages[1].src, Q3BlendFactor::SrcAlpha);
}

bool Mentions(const Q3ScriptResult& r, const std::string& text) {
  for (const std::string& w : r.warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

TEST(Q3Shader, MalformedShadersAreSkippedWithTheirLine) {
  // Line 2: a name without a block; line 3: good; line 4: a stray }; line 5: a block nested in a
  // stage; line 6: good again; line 7: never closed.
  const char* text =
      "\n"
      "nameonly\n"
      "good1 { { map a.tga } }\n"
      "}\n"
      "bad { { { map x } } }\n"
      "good2 { surfaceparm nodraw }\n"
      "open { { map y.tga }\n";
  const Q3ScriptResult r = ParseQ3Shaders(text, "f.shader");
  std::vector<std::string> names;
  for (const Q3Shader& s : r.shaders) names.push_back(s.name);
  EXPECT_EQ(names, (std::vector<std::string>{"good1", "good2"}));
  EXPECT_TRUE(Mentions(r, "f.shader:3: expected '{' after shader \"nameonly\""));
  EXPECT_TRUE(Mentions(r, "f.shader:4: '}' outside any block"));
  EXPECT_TRUE(Mentions(r, "f.shader:5: shader \"bad\": a block inside a stage"));
  EXPECT_TRUE(Mentions(r, "f.shader:7: shader \"open\": block not closed"));
  EXPECT_TRUE(r.shaders[1].nodraw);
}

TEST(Q3Shader, BadParametersWarnButKeepTheShader) {
  const Q3ScriptResult r = ParseQ3Shaders(
      "s {\n { map a\n blendFunc GL_NOPE GL_ONE\n tcMod scale x\n rgbGen const ( 1 ) } }", "g");
  ASSERT_EQ(r.shaders.size(), 1u);
  EXPECT_FALSE(r.shaders[0].stages[0].blended);
  EXPECT_TRUE(Mentions(r, "g:3: unknown blendFunc"));
  EXPECT_TRUE(Mentions(r, "g:4: tcMod scale needs two numbers"));
  EXPECT_TRUE(Mentions(r, "g:5: rgbGen const needs"));
}

TEST(Q3Shader, StagesAndWarningsAreBounded) {
  std::string text = "many {\n";
  for (int i = 0; i < 20; ++i) text += "{ map s" + std::to_string(i) + " }\n";
  text += "}\n";
  for (int i = 0; i < 1000; ++i) text += "}\n";
  const Q3ScriptResult r = ParseQ3Shaders(text, "m");
  ASSERT_EQ(r.shaders.size(), 1u);
  EXPECT_EQ(r.shaders[0].stages.size(), kMaxQ3Stages);
  EXPECT_EQ(r.shaders[0].stages.back().map, "s7");
  EXPECT_EQ(r.warnings.size(), 256u);
}

// A large script (10 MB: a thousand times the biggest of OpenArena's) parses fully, and an
// endless nest of braces ends as one unclosed shader.
TEST(Q3Shader, HugeInputs) {
  std::string text;
  const std::string one =
      "textures/x/y\n{\n\tsurfaceparm nolightmap\n\t{\n\t\tmap textures/x/y.tga\n"
      "\t\tblendfunc add\n\t}\n}\n";
  while (text.size() < 10'000'000) text += one;
  const Q3ScriptResult r = ParseQ3Shaders(text, "huge");
  EXPECT_EQ(r.shaders.size(), text.size() / one.size());
  EXPECT_TRUE(r.warnings.empty());
  const std::string nest = "n " + std::string(1'000'000, '{');
  const Q3ScriptResult n = ParseQ3Shaders(nest, "nest");
  EXPECT_TRUE(n.shaders.empty());
  EXPECT_EQ(n.warnings.size(), 1u);
}

}  // namespace
}  // namespace gimbal
